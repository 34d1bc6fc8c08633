//! Bad command lines and bad scene files meet a message naming the flag or the file and
//! field, with what is allowed, exit code 2, and nothing written (issue 13, item 6).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sphsolid"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-cli-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

fn write_scene(name: &str, bytes: &[u8]) -> PathBuf {
    let d = temp_dir(&format!("scene-{name}"));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Runs `sphsolid run SCENE --out OUT args…` and checks it is refused (exit 2, nothing in
/// OUT); its standard error.
fn refused_run(scene: &Path, args: &[&str], tag: &str) -> String {
    let out = temp_dir(tag);
    let t0 = Instant::now();
    let o: Output = bin().arg("run").arg(scene).args(["--quiet", "--out"]).arg(&out).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{tag}: {stderr}");
    assert!(!out.exists(), "{tag}: the refused run created {}", out.display());
    assert!(t0.elapsed() < Duration::from_secs(20), "{tag}: took {:?}", t0.elapsed());
    stderr
}

fn refused_check(scene: &Path) -> String {
    let o = bin().arg("check").arg(scene).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(o.stdout.is_empty());
    stderr
}

#[test]
fn thread_counts_are_checked_before_the_pool_and_the_scene() {
    let good = scene_path("two_blocks_2d.toml");
    // A refused scene too: the flag is refused first, at once (10000 used to build the pool
    // first and not finish in 60 s).
    let bad = write_scene("refused.toml", b"name = 3\n");
    for (value, scene) in [("-1", &good), ("0", &good), ("10000", &good), ("10000", &bad), ("two", &good), ("1.5", &good)] {
        let stderr = refused_run(scene, &["--threads", value], &format!("threads{value}"));
        assert!(stderr.contains(&format!("invalid value '{value}' for '--threads")), "{stderr}");
        assert!(stderr.contains("must be a whole number from 1 to") && stderr.contains("available cores"), "{stderr}");
        assert!(!stderr.contains("-- "), "no `-- {value}` suggestion: {stderr}");
    }
}

#[test]
fn a_file_that_is_not_utf8_names_the_byte() {
    let mut bytes = std::fs::read(scene_path("two_blocks_2d.toml")).unwrap();
    let at = bytes.windows(10).position(|w| w == b"aluminium\"").unwrap() + 3;
    bytes[at] = 0xff;
    let p = write_scene("latin1.toml", &bytes);
    let stderr = refused_check(&p);
    let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
    assert!(stderr.contains("field `(file encoding)`"), "{stderr}");
    assert!(stderr.contains(&format!("byte {at} (line {line}, column")), "{stderr}");
    refused_run(&p, &[], "latin1");
}

#[test]
fn a_file_cut_after_an_equals_sign_says_a_value_is_missing() {
    let text = std::fs::read_to_string(scene_path("two_blocks_2d.toml")).unwrap();
    let cut = text.find("end_time =").unwrap() + "end_time =".len();
    let p = write_scene("cut.toml", &text.as_bytes()[..cut]);
    let stderr = refused_check(&p);
    let line = text[..cut].matches('\n').count() + 1;
    assert!(stderr.contains(&format!("not valid TOML (line {line}, column 11): a value is missing after `=`")), "{stderr}");
}

#[test]
fn a_ten_megabyte_name_gives_a_short_message() {
    let text = std::fs::read_to_string(scene_path("two_blocks_2d.toml")).unwrap();
    let long = "a".repeat(10_000_000);
    let p = write_scene("long_name.toml", text.replace("name = \"two_blocks_2d\"", &format!("name = \"{long}\"")).as_bytes());
    let stderr = refused_check(&p);
    assert!(stderr.len() < 1000, "{} bytes", stderr.len());
    assert!(stderr.contains("field `name`") && stderr.contains("at most 200 bytes"), "{stderr}");
    // An echoed value is cut with its length.
    let p = write_scene("long_material.toml", text.replace("material = \"aluminium\"", &format!("material = \"{long}\"")).as_bytes());
    let stderr = refused_check(&p);
    assert!(stderr.len() < 1000 && stderr.contains("…(10000000 characters)"), "{stderr}");
    // The two 10 MB files are not left behind.
    for name in ["long_name.toml", "long_material.toml"] {
        let _ = std::fs::remove_dir_all(temp_dir(&format!("scene-{name}")));
    }
}

#[test]
fn check_refuses_what_run_would_refuse() {
    let text = std::fs::read_to_string(scene_path("two_blocks_2d.toml")).unwrap();
    let p = write_scene("interval.toml", text.replace("output_interval = 1.0e-5", "output_interval = 1e-300").as_bytes());
    let stderr = refused_check(&p);
    assert!(stderr.contains("field `run.output_interval`") && stderr.contains("`run.max_snapshots` = 10000"), "{stderr}");
    refused_run(&p, &[], "interval");
    let p = write_scene("dt.toml", text.replace("cfl = 0.3", "cfl = 0.3\ndt = 1.0e-3").as_bytes());
    let stderr = refused_check(&p);
    assert!(stderr.contains("field `run.dt`") && stderr.contains("above the stable limit"), "{stderr}");
    let p =
        write_scene("fine.toml", text.replacen("spacing = 1.0e-3\nvelocity = [-20.0", "spacing = 1.0e-5\nvelocity = [-20.0", 1).as_bytes());
    let stderr = refused_check(&p);
    assert!(stderr.contains("field `bodies[1].spacing`") && stderr.contains("candidates in the neighbour grid"), "{stderr}");
    refused_run(&p, &[], "fine");
}
