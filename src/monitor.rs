//! Energy accounting of a run (docs/theory.md §16): stored energies (kinetic, elastic strain,
//! plastic dissipation, contact) and the integrated work of boundaries and numerical forces, with
//! the balance error (16.8)
//!
//!   [K + U_strain + D_plastic + D_numerical + D_damping + U_contact − W_ext] − [same at t = 0]
//!
//! over the largest energy magnitude met in the run. Zero up to time-integration and SPH
//! consistency errors; a growing error is a sign of instability.

/// Energies stored in the state at one instant (J; J/m in 2D).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyState {
    pub kinetic: f64,
    /// Σ V ½σ:C⁻¹:σ over deformable bodies.
    pub strain: f64,
    /// Σ (m e − V ½σ:C⁻¹:σ) over plastic bodies, e the specific stress work.
    pub plastic: f64,
    /// Penalty contact potential.
    pub contact: f64,
}

impl EnergyState {
    /// K + U_strain + D_plastic + U_contact (J).
    pub fn stored(&self) -> f64 {
        self.kinetic + self.strain + self.plastic + self.contact
    }
}

/// Integrated quantities of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyAccount {
    initial: f64,
    /// Work done on the model by prescribed velocities, rigid bodies and tractions (J).
    pub external_work: f64,
    /// Energy taken by artificial viscosity and artificial stress (J).
    pub numerical_dissipation: f64,
    /// Energy taken by mass-proportional damping (J).
    pub damping_dissipation: f64,
    scale: f64,
}

/// One row of energy.csv.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EnergyReport {
    pub time: f64,
    pub kinetic: f64,
    pub strain_energy: f64,
    pub plastic_dissipation: f64,
    pub numerical_dissipation: f64,
    pub damping_dissipation: f64,
    pub contact_energy: f64,
    pub external_work: f64,
    /// Signed balance error over the largest energy magnitude of the run (dimensionless).
    pub balance_error: f64,
}

impl EnergyAccount {
    pub fn start(&mut self, s: &EnergyState) {
        self.initial = s.stored();
        self.scale = s.kinetic.abs().max(s.strain.abs()).max(s.stored().abs());
    }

    /// Every field, for a checkpoint: initial bracket, external work, numerical and damping
    /// dissipation, scale (J).
    pub fn to_parts(&self) -> [f64; 5] {
        [self.initial, self.external_work, self.numerical_dissipation, self.damping_dissipation, self.scale]
    }

    /// The account [`Self::to_parts`] gave.
    pub fn from_parts(p: [f64; 5]) -> Self {
        EnergyAccount { initial: p[0], external_work: p[1], numerical_dissipation: p[2], damping_dissipation: p[3], scale: p[4] }
    }

    /// The bracket of (16.8) at t = 0 (J).
    pub fn initial(&self) -> f64 {
        self.initial
    }

    /// E_scale of (16.8) as met at the reports so far (J).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The bracket of (16.8) now, before subtracting its value at t = 0 (J).
    pub fn total(&self, s: &EnergyState) -> f64 {
        s.stored() + self.numerical_dissipation + self.damping_dissipation - self.external_work
    }

    pub fn add_step(&mut self, external_work: f64, numerical_dissipation: f64, damping_dissipation: f64) {
        self.external_work += external_work;
        self.numerical_dissipation += numerical_dissipation;
        self.damping_dissipation += damping_dissipation;
    }

    pub fn report(&mut self, time: f64, s: &EnergyState) -> EnergyReport {
        let total = s.stored() + self.numerical_dissipation + self.damping_dissipation - self.external_work;
        self.scale = self.scale.max(s.kinetic.abs()).max((s.strain + s.plastic).abs()).max(self.external_work.abs()).max(s.stored().abs());
        let balance_error = if self.scale > 0.0 { (total - self.initial) / self.scale } else { 0.0 };
        EnergyReport {
            time,
            kinetic: s.kinetic,
            strain_energy: s.strain,
            plastic_dissipation: s.plastic,
            numerical_dissipation: self.numerical_dissipation,
            damping_dissipation: self.damping_dissipation,
            contact_energy: s.contact,
            external_work: self.external_work,
            balance_error,
        }
    }
}
