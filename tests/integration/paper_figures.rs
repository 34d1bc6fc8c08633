//! The figure machinery of `cargo run --release --example paper_figures` (issue 15, items 2–3)
//! on a shortened run: the offset collision to 30 µs. [`generate`] must write the pictures at the
//! asked times and size, the Fig. 7 CSV with a monotone strain history (the punch only presses in
//! this early), `large_deformation.csv` with one row per time, and a gallery that links them all.
//! A second test checks the full plan without running it: every scene loads and every picture
//! time is an output time of its run.

use sphsolid::figures::{generate, paper_plan, FigureRun, Picture, Plan};
use sphsolid::render::camera::Slice;
use sphsolid::render::Size;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-figures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn png_size(path: &Path) -> (u32, u32) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let info = dec.read_info().unwrap();
    (info.info().width, info.info().height)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let headers = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|rec| rec.unwrap().iter().map(String::from).collect()).collect();
    (headers, rows)
}

#[test]
fn shortened_offset_collision_gives_every_output() {
    let (out, work) = (temp_dir("out"), temp_dir("work"));
    let times = vec![1.0e-5, 3.0e-5];
    let plan = Plan {
        runs: vec![FigureRun {
            figure: "figtest",
            title: "test".into(),
            caption: "shortened offset collision".into(),
            scene: root().join("scenes/paper_offset_collision.toml"),
            end_time: Some(3.0e-5),
            output_interval: Some(2.0e-6),
            times: times.clone(),
            pictures: vec![
                Picture::plastic(),
                Picture::slice("top", "top layer", "von_mises", Slice { axis: 2, position: 4.5e-3, thickness: None }, true),
            ],
            stress_strain_probe: Some("P".into()),
            large_deformation: true,
            perforation: false,
            perforation_against: None,
        }],
        out_dir: out.clone(),
        work_dir: work.clone(),
        size: Size { width: 400, height: 300 },
    };
    let report = generate(&plan).unwrap();

    let pngs = ["figtest_0010us_plastic.png", "figtest_0030us_plastic.png", "figtest_0010us_top.png", "figtest_0030us_top.png"];
    for name in pngs {
        let p = out.join(name);
        assert!(report.files.contains(&p), "{name} not reported: {:?}", report.files);
        assert_eq!(png_size(&p), (400, 300), "{name}");
    }
    // Only what the report lists is in the output folder (no leftover temporary folder).
    let mut listed: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().path()).collect();
    listed.sort();
    let mut reported = report.files.clone();
    reported.sort();
    assert_eq!(listed, reported);

    // Fig. 7: one row per output time (0, 2, …, 30 µs), strain growing monotonically.
    let (headers, rows) = read_csv(&out.join("fig07_stress_strain_P.csv"));
    assert_eq!(headers, ["time_s", "strain_zz_compressive", "stress_zz_compressive_Pa", "strain_equivalent", "von_mises_Pa", "eqps"]);
    assert_eq!(rows.len(), 16);
    let col = |k: usize| rows.iter().map(|r| r[k].parse::<f64>().unwrap()).collect::<Vec<_>>();
    let (t, ezz, szz, eeq, svm) = (col(0), col(1), col(2), col(3), col(4));
    for k in 1..rows.len() {
        assert!(t[k] > t[k - 1], "time not increasing at row {k}");
        assert!(ezz[k] > ezz[k - 1] && eeq[k] > eeq[k - 1], "strain not increasing at row {k}: {ezz:?} {eeq:?}");
    }
    // Compressive and elastic this early: both stresses positive and σ_vM ≈ 3G ε_eq for the deviator.
    let g = 68.6e9 / (2.0 * 1.3);
    let last = rows.len() - 1;
    assert!(szz[last] > 0.0 && svm[last] > 0.0);
    assert!((svm[last] / (3.0 * g * eeq[last]) - 1.0).abs() < 0.05, "σ_vM = {} vs 3G ε_eq = {}", svm[last], 3.0 * g * eeq[last]);
    assert_eq!(report.stress_strain.len(), 16);
    assert!(out.join("fig07_stress_strain_P.png").exists());

    // Large-deformation numbers at each time: this early B is barely compressed.
    let (headers, rows) = read_csv(&out.join("large_deformation.csv"));
    assert_eq!(headers[..5], ["scene", "time_s", "volume_ratio", "min_distance_over_dx", "balance_error"]);
    assert_eq!(rows.len(), times.len());
    for (row, &t) in rows.iter().zip(&times) {
        let v = |k: usize| row[k].parse::<f64>().unwrap();
        assert!((v(1) - t).abs() < 1e-9, "{row:?}");
        assert!(v(2) < 1.0 && v(2) > 0.999, "volume ratio {row:?}");
        assert!(v(3) > 0.97 && v(3) <= 1.0 + 1e-9, "smallest distance {row:?}");
        assert!(v(4).abs() < 0.05, "energy balance {row:?}");
    }
    // Volume shrinks as A presses in.
    assert!(report.large_deformation[1].volume_ratio < report.large_deformation[0].volume_ratio);

    let gallery = std::fs::read_to_string(out.join("GALLERY.md")).unwrap();
    for name in pngs.iter().chain(&["fig07_stress_strain_P.csv", "fig07_stress_strain_P.png", "large_deformation.csv"]) {
        assert!(gallery.contains(&format!("]({name})")), "GALLERY.md does not link {name}");
    }
    assert!(gallery.contains("first snapshot with a yielded particle") || gallery.contains("no particle yields"), "{gallery}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn the_paper_plan_names_loadable_scenes_and_output_times() {
    let plan = paper_plan(root());
    assert!(plan.out_dir.ends_with("results/figures"));
    let figures: Vec<_> = plan.runs.iter().map(|r| r.figure).collect();
    for f in ["fig06", "fig09", "fig10_offset", "fig10_headon", "fig12"] {
        assert!(figures.contains(&f), "{f} missing from {figures:?}");
    }
    assert!(plan.runs.iter().any(|r| r.stress_strain_probe.is_some()), "no Fig. 7");
    for run in &plan.runs {
        let scene = sphsolid::scene::load(&run.scene).unwrap();
        let end = run.end_time.unwrap_or(scene.run.end_time);
        let every = run.output_interval.unwrap_or(scene.run.output_interval);
        for &t in &run.times {
            assert!(t <= end * (1.0 + 1e-12), "{}: {t} s after the end {end} s", run.figure);
            let k = t / every;
            assert!((k - k.round()).abs() < 1e-6, "{}: {t} s is not an output time (every {every} s)", run.figure);
        }
        if let Some(p) = &run.stress_strain_probe {
            assert!(scene.probes.iter().any(|q| &q.name == p), "{}: no probe {p}", run.figure);
        }
    }
}
