//! `[materials.<name>]`: the elastic constants and, when present, the plasticity of each
//! material; the hardening law decides which parameters it takes.

use super::format::num;
use super::Checker;
use crate::error::Result;
use crate::material::{Elastic, Hardening, Material, PlasticIntegrator, VonMises};
use crate::scene::read::key_segment;
use crate::scene::schema::{self, HardeningLaw, Integrator};

impl Checker<'_> {
    pub(super) fn material(&self, name: &str, m: &schema::MaterialFile) -> Result<Material> {
        let at = format!("materials.{}", key_segment(name));
        let elastic = Elastic {
            density: self.positive(&format!("{at}.density"), m.density)?,
            youngs_modulus: self.positive(&format!("{at}.youngs_modulus"), m.youngs_modulus)?,
            poisson_ratio: self.interval(
                &format!("{at}.poisson_ratio"),
                m.poisson_ratio,
                m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5,
                "(-1, 0.5)",
            )?,
        };
        let Some(p) = &m.plasticity else {
            return Ok(Material::Elastic(elastic));
        };
        let at = format!("{at}.plasticity");
        let yield_stress = self.positive(&format!("{at}.yield_stress"), p.yield_stress)?;
        let f_c = format!("{at}.hardening_c");
        let f_n = format!("{at}.hardening_n");
        let f_h = format!("{at}.hardening_modulus");
        let hardening = match p.hardening {
            HardeningLaw::Power => {
                let why = "hardening = \"power\" needs hardening_c and hardening_n";
                let c = self.positive(&f_c, self.required(&f_c, p.hardening_c, why)?)?;
                let n = self.required(&f_n, p.hardening_n, why)?;
                if !(n >= 1.0 && n.is_finite()) {
                    return Err(self.err(&f_n, format!("got {}; must be >= 1", num(n))));
                }
                self.not_allowed(&f_h, &p.hardening_modulus, "hardening_modulus belongs to hardening = \"linear\"")?;
                Hardening::Power { c, n }
            }
            HardeningLaw::Linear => {
                let h = self.required(&f_h, p.hardening_modulus, "hardening = \"linear\" needs hardening_modulus")?;
                if !(h >= 0.0 && h.is_finite()) {
                    return Err(self.err(&f_h, format!("got {}; must be >= 0 (softening is not supported)", num(h))));
                }
                let why = "hardening_c and hardening_n belong to hardening = \"power\"";
                self.not_allowed(&f_c, &p.hardening_c, why)?;
                self.not_allowed(&f_n, &p.hardening_n, why)?;
                Hardening::Linear { modulus: h }
            }
            HardeningLaw::Perfect => {
                let why = "hardening = \"perfect\" takes no hardening parameters";
                self.not_allowed(&f_c, &p.hardening_c, why)?;
                self.not_allowed(&f_n, &p.hardening_n, why)?;
                self.not_allowed(&f_h, &p.hardening_modulus, why)?;
                Hardening::Perfect
            }
        };
        let integrator = match p.integrator {
            Integrator::RadialReturn => PlasticIntegrator::RadialReturn,
            Integrator::DpMatrix => PlasticIntegrator::DpMatrix,
        };
        let failure_strain = match p.failure_strain {
            None => f64::INFINITY,
            Some(v) => self.positive(&format!("{at}.failure_strain"), v)?,
        };
        Ok(Material::VonMises(VonMises { elastic, yield_stress, hardening, integrator, failure_strain }))
    }
}
