//! `sphsolid render` on a real run (issue 15, item 1): the paper's offset collision (< 1 s) is run
//! once, then rendered. The pictures must have the asked size, show the particles that the run
//! records as plastic black exactly where the run puts them (and elastic ones not), and every
//! bad request must be refused with exit code 2, naming what is wrong, writing nothing.

use sphsolid::render::snapshot::{Series, Snapshot};
use sphsolid::render::{render, RenderOptions, Size};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The run, made once for all tests of this file.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = temp_dir("run");
        let scene = sphsolid::scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper_offset_collision.toml")).unwrap();
        let opts = sphsolid::run::RunOptions { out_dir: dir.clone(), quiet: true, ..Default::default() };
        sphsolid::run::run(&scene, &opts).unwrap();
        dir
    })
}

/// Width, height and RGB bytes of a PNG written by the renderer.
fn decode(path: &Path) -> (usize, usize, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width as usize, info.height as usize, buf)
}

/// The brightest channel (0–255) of the pixel under run coordinates `p`.
fn pixel_max(img: &(usize, usize, Vec<u8>), x: f64, y: f64) -> u8 {
    let (w, h, bytes) = img;
    let (i, j) = (x.floor() as usize, y.floor() as usize);
    assert!(i < *w && j < *h, "({x}, {y}) outside the {w}x{h} picture");
    let k = 3 * (j * w + i);
    bytes[k..k + 3].iter().copied().max().unwrap()
}

/// A cut through the most strained particle of the last snapshot, half a spacing thick so it
/// holds one lattice layer: every particle in it is seen, none hides another. With
/// `--plastic-black`, the pixel under each plastic particle's centre (projected by the returned
/// camera from positions read back from the snapshot) must be black-ish, and under each elastic
/// particle clear of every plastic disc it must not; without the flag the plastic ones are not
/// black either, so the black comes from the run's plastic field.
#[test]
fn plastic_particles_are_black_where_the_run_says() {
    let series = Series::open(run_dir()).unwrap();
    let last = series.entries.last().unwrap().clone();
    let snap = Snapshot::read(&last.file).unwrap();
    let eqps = &snap.array("eqps").unwrap().values;
    let (imax, &emax) = eqps.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap();
    assert!(emax > 0.0, "the run must have yielded by its last snapshot");
    let xcut = snap.points[imax][0];
    let thickness = 0.5e-3; // half the scene's 1 mm spacing
    let in_cut: Vec<usize> = (0..snap.points.len()).filter(|&i| (snap.points[i][0] - xcut).abs() <= 0.5 * thickness).collect();

    for black in [true, false] {
        let out = temp_dir(&format!("cut-{black}"));
        let opts = RenderOptions {
            time: Some(last.time),
            slice: Some(format!("x={xcut},{thickness}").parse().unwrap()),
            plastic_black: black,
            color: "von_mises".into(),
            size: Size { width: 640, height: 480 },
            out: Some(out.clone()),
            ..RenderOptions::default()
        };
        let written = render(run_dir(), &opts).unwrap();
        assert_eq!(written.len(), 1);
        assert_eq!(written[0].index, last.index);
        let img = decode(&written[0].path);
        assert_eq!((img.0, img.1), (640, 480));
        let cam = written[0].camera;
        let px: Vec<(f64, f64)> = in_cut.iter().map(|&i| cam.project(&snap.points[i])).map(|(x, y, _)| (x, y)).collect();
        let plastic: Vec<bool> = in_cut.iter().map(|&i| eqps[i] > 0.0).collect();
        let (mut n_plastic, mut n_elastic) = (0, 0);
        for (k, &(x, y)) in px.iter().enumerate() {
            let m = pixel_max(&img, x, y);
            if plastic[k] {
                n_plastic += 1;
                if black {
                    assert!(m < 60, "plastic particle {} at pixel ({x:.0}, {y:.0}) is not black: {m}", in_cut[k]);
                } else {
                    assert!(m > 100, "without --plastic-black, particle {} at ({x:.0}, {y:.0}) is dark: {m}", in_cut[k]);
                }
            } else {
                let clear = px.iter().zip(&plastic).all(|(&(u, v), &p)| !p || (u - x).hypot(v - y) > written[0].radius + 2.0);
                if clear {
                    n_elastic += 1;
                    assert!(m > 100, "elastic particle {} at pixel ({x:.0}, {y:.0}) is dark: {m}", in_cut[k]);
                }
            }
        }
        assert!(n_plastic >= 1 && n_elastic >= 10, "the cut should hold both kinds: {n_plastic} plastic, {n_elastic} elastic");
        std::fs::remove_dir_all(&out).ok();
    }
}

/// Without `--time`, one picture per snapshot, named by index and field, in `<run>/render`.
#[test]
fn every_snapshot_is_rendered_into_the_run_folder() {
    let series = Series::open(run_dir()).unwrap();
    let opts = RenderOptions { color: "displacement".into(), size: Size { width: 400, height: 300 }, ..RenderOptions::default() };
    let written = render(run_dir(), &opts).unwrap();
    assert_eq!(written.len(), series.entries.len());
    for (r, e) in written.iter().zip(&series.entries) {
        assert_eq!(r.path, run_dir().join("render").join(format!("snapshot_{:05}_displacement.png", e.index)));
        assert_eq!(r.camera.view, sphsolid::render::camera::View::Iso, "a 3D run defaults to the iso view");
    }
    let img = decode(&written[written.len() - 1].path);
    assert_eq!((img.0, img.1), (400, 300));
}

/// Runs `sphsolid render ARGS --out FRESH` and returns (exit code, stderr, whether FRESH exists).
fn refuse(name: &str, run: &Path, args: &[&str]) -> (Option<i32>, String, bool) {
    let out = temp_dir(&format!("refused-{name}"));
    let o = Command::new(env!("CARGO_BIN_EXE_sphsolid")).arg("render").arg(run).args(args).arg("--out").arg(&out).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned(), out.exists())
}

#[test]
fn bad_requests_are_refused_naming_what_is_wrong_and_write_nothing() {
    let run = run_dir();
    let (t0, t1) = Series::open(run).unwrap().time_range();
    let empty = temp_dir("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let range = format!("{t0:e} s to {t1:e} s");
    let cases: [(&str, &Path, &[&str], &[&str]); 8] = [
        ("empty", &empty, &[], &["no snapshots"]),
        ("missing", &empty.join("nope"), &[], &["nope", "cannot read"]),
        ("field", run, &["--color", "temperature"], &["--color", "`temperature`", "eqps", "von_mises", "displacement_x", "stress_xy"]),
        ("time", run, &["--time", "1.0"], &["--time", "outside the run", &range]),
        ("view", run, &["--view", "side"], &["--view", "`side`", "iso, x, y, z"]),
        ("slice", run, &["--slice", "w=0.1"], &["--slice", "`w` is not an axis", "axis=position[,thickness]"]),
        ("slice-empty", run, &["--slice", "z=1.0"], &["--slice", "holds no particle", "span z"]),
        ("size", run, &["--size", "100"], &["--size", "`100`", "WIDTHxHEIGHT"]),
    ];
    for (name, dir, args, needles) in cases {
        let (code, err, written) = refuse(name, dir, args);
        assert_eq!(code, Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` missing from: {err}");
        }
        assert!(!written, "{name}: the output folder was created");
    }
    std::fs::remove_dir_all(&empty).ok();
}
