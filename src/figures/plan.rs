//! What [`super::generate`] is asked to do: the runs, the pictures drawn from each, and the
//! paper's plan ([`paper_plan`]: Figs. 6, 7, 9, 10, 12 from the shipped scenes).

use crate::render::camera::{Slice, View};
use crate::render::Size;
use std::path::{Path, PathBuf};

/// One picture per listed time: how it is drawn and what the gallery says it shows.
#[derive(Clone, Debug)]
pub struct Picture {
    /// File-name suffix, e.g. `plastic` or `eqps_slice`.
    pub suffix: &'static str,
    /// One line for the gallery.
    pub label: &'static str,
    pub color: &'static str,
    pub view: Option<View>,
    pub slice: Option<Slice>,
    pub plastic_black: bool,
}

impl Picture {
    /// Plastic particles black, iso view (the paper's pictures).
    pub fn plastic() -> Picture {
        Picture {
            suffix: "plastic",
            label: "plastic particles black (the paper's marking), coloured by eqps",
            color: "eqps",
            view: Some(View::Iso),
            slice: None,
            plastic_black: true,
        }
    }
    /// Coloured by `color` in a cut.
    pub fn slice(suffix: &'static str, label: &'static str, color: &'static str, slice: Slice, plastic_black: bool) -> Picture {
        Picture { suffix, label, color, view: None, slice: Some(slice), plastic_black }
    }
}

/// One run of a scene and what is drawn from it.
#[derive(Clone, Debug)]
pub struct FigureRun {
    /// Figure tag used in file names and headings, e.g. `fig06`.
    pub figure: &'static str,
    /// Heading of its gallery section.
    pub title: String,
    /// What the paper's figure shows, in our words.
    pub caption: String,
    pub scene: PathBuf,
    /// Overrides of the scene's `[run]` keys (`None`: as in the file).
    pub end_time: Option<f64>,
    pub output_interval: Option<f64>,
    /// Times (s) of the pictures: the snapshot nearest each.
    pub times: Vec<f64>,
    pub pictures: Vec<Picture>,
    /// Probe whose stress–strain history is Fig. 7.
    pub stress_strain_probe: Option<String>,
    /// Report B's volume, clumping and energy balance at `times` (Fig. 10).
    pub large_deformation: bool,
    /// Report the force–displacement curve to perforation ([`perforation`]).
    pub perforation: bool,
    /// With `perforation`: the figure tag of an earlier perforation run of the same scene at
    /// another drive speed, whose curve the chart shows beside this one and the gallery compares
    /// (relative L2 of the mean force, [`perforation::relative_l2`]).
    pub perforation_against: Option<&'static str>,
}

/// Everything [`generate`] does.
#[derive(Clone, Debug)]
pub struct Plan {
    pub runs: Vec<FigureRun>,
    /// Pictures, CSVs and `GALLERY.md` (e.g. `results/figures`).
    pub out_dir: PathBuf,
    /// Run outputs (snapshots), one folder per scene (e.g. `out/paper_figures`).
    pub work_dir: PathBuf,
    pub size: Size,
}

/// The paper's figures from the scenes in `root/scenes`, into `root/results/figures`, runs in
/// `root/out/paper_figures`. Pictures 800×600.
pub fn paper_plan(root: &Path) -> Plan {
    let scene = |name: &str| root.join("scenes").join(format!("{name}.toml"));
    let cut = |axis, position| Slice { axis, position, thickness: None };
    let small_times = vec![6.0e-5, 9.0e-5, 1.2e-4];
    let large_times = vec![1.0e-3, 3.0e-3, 5.0e-3];
    // The pipe cut through its middle, the failed particles marked (the perforation runs).
    let failed_cut = Picture::slice(
        "failed_cut",
        "cut at y = 0, 1.2 mm thick, coloured by failure (1 = failed)",
        "failed",
        Slice { axis: 1, position: 0.0, thickness: Some(1.2e-3) },
        false,
    );
    // B's top layer (z = 4.5 mm) seen from above: the contact face, which A hides in the iso view.
    let top_layer = Picture::slice("top_layer", "B's top layer (z = 4.5 mm) from above, plastic black", "eqps", cut(2, 4.5e-3), true);
    let large = |figure, which: &str, name: &str, probe: Option<&str>| {
        FigureRun {
        figure,
        title: format!("Fig. 10 — large deformation, {which} collision, 1, 3 and 5 ms"),
        caption: format!(
            "The {which} collision carried on to 5 ms (0.5 mm of indentation at 0.1 m/s): block B's deformation at 1, 3 and 5 ms. \
             The paper notes that plastic volume is not held constant and that particles tend to clump locally; the table below measures both."
        ),
        scene: scene(name),
        end_time: None,
        output_interval: None,
        times: large_times.clone(),
        pictures: vec![Picture::plastic(), Picture::slice("eqps_cut", "cut at y = 5.5 mm, coloured by eqps", "eqps", cut(1, 5.5e-3), false)],
        stress_strain_probe: probe.map(String::from),
        large_deformation: true,
        perforation: false,
        perforation_against: None,
    }
    };
    Plan {
        runs: vec![
            FigureRun {
                figure: "fig06",
                title: "Fig. 6 — offset collision: plastic zone growth".into(),
                caption: "Steel block A pressed at 0.1 m/s onto aluminium block B off centre; particles that have yielded are black at \
                          6, 9 and 12 × 10⁻⁵ s. In the paper the plastic zone appears on the contact face and grows towards the corner under \
                          the punch. The second row shows B's top layer from above, which A hides in the first."
                    .into(),
                scene: scene("paper_offset_collision"),
                end_time: None,
                output_interval: None,
                times: small_times.clone(),
                pictures: vec![Picture::plastic(), top_layer.clone()],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: false,
                perforation_against: None,
            },
            FigureRun {
                figure: "fig09",
                title: "Fig. 9 — head-on collision: plastic zone".into(),
                caption: "The same blocks, A centred on B. In the paper, yield starts at the corners of the contact face and spreads round \
                          it into a ring, while a large plastic zone develops inside B. To compare: B's top layer from above (first row) and a \
                          cut through B under the punch (second row)."
                    .into(),
                scene: scene("paper_headon_collision"),
                end_time: None,
                output_interval: None,
                times: small_times,
                pictures: vec![top_layer.clone(), Picture::slice("plastic_cut", "cut at y = 4.5 mm through B, plastic black", "eqps", cut(1, 4.5e-3), true)],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: false,
                perforation_against: None,
            },
            large("fig10_offset", "offset", "paper_offset_collision_5ms", Some("P")),
            large("fig10_headon", "head-on", "paper_headon_collision_5ms", None),
            FigureRun {
                figure: "fig12",
                title: "Fig. 12 — pipe penetration".into(),
                caption: "A rigid steel beam driven side-on at 0.1 m/s into an aluminium pipe; the paper shows the plastic zone spreading \
                          from the contact at 10, 14 and 16 × 10⁻⁵ s, and ran 500 steps of 10⁻⁶ s. Here the run goes to 5 × 10⁻⁴ s, the length of the paper's \
                          run, since in this model the wall yields later than the paper's pictures show (first yield below). At 0.1 m/s the beam has \
                          moved 0.05 mm by then: the wall only dents. The next section carries the run on to perforation."
                    .into(),
                scene: scene("paper_pipe_penetration_fig12"),
                end_time: None,
                output_interval: None,
                times: vec![1.0e-4, 1.4e-4, 1.6e-4, 4.0e-4, 5.0e-4],
                pictures: vec![Picture::slice("plastic_cut", "cut at x = 0, 1.2 mm thick (the beam's middle layer and the pipe's two nearest), plastic black", "eqps", Slice { axis: 0, position: 0.0, thickness: Some(1.2e-3) }, true)],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: false,
                perforation_against: None,
            },
            FigureRun {
                figure: "fig12_perforation",
                title: "Fig. 12 carried on — perforation of the pipe".into(),
                caption: "The same pipe and beam with a failure strain for the aluminium (ε̄f = 0.3, docs/theory.md §26), the beam driven \
                          at 2 m/s with the artificial viscosity at α = 0.05, quasi-static as tests/integration/long/failure.rs checks, through 4.5 mm. The crown under the beam's face is sheared off \
                          along the face's edges and pushed in. Cuts through the pipe's middle (y = 0, seen along y) coloured by failure: red \
                          particles have failed and carry only pressure."
                    .into(),
                scene: scene("pipe_perforation"),
                end_time: None,
                output_interval: None,
                times: vec![5.0e-4, 1.0e-3, 1.5e-3, 2.25e-3],
                pictures: vec![failed_cut.clone()],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: true,
                perforation_against: None,
            },
            FigureRun {
                figure: "fig12_perforation_paper_speed",
                title: "Fig. 12 carried on — perforation at the paper's drive speed, 0.1 m/s".into(),
                caption: "The perforation scene with the beam at the paper's 0.1 m/s, everything else as at 2 m/s, through 3 mm of travel \
                          (0.6 million steps, the longest run of this gallery). The chart sets its force–displacement curve beside the \
                          2 m/s one, and the text below compares the two: before the first failure the difference measures the 2 m/s \
                          drive's rate effect; after it, the order in which single particles fail (docs/theory.md §26). Cuts as above."
                    .into(),
                scene: scene("pipe_perforation_paper_speed"),
                end_time: None,
                output_interval: None,
                times: vec![1.0e-2, 2.0e-2, 3.0e-2],
                pictures: vec![failed_cut.clone()],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: true,
                perforation_against: Some("fig12_perforation"),
            },
        ],
        out_dir: root.join("results").join("figures"),
        work_dir: root.join("out").join("paper_figures"),
        size: Size { width: 800, height: 600 },
    }
}
