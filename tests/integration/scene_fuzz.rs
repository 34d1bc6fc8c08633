//! The fuzz tier (issue 13, item 7): mutations of the shipped scenes through the parser, the
//! validator, the lattice fill and the solver's set-up, with a fixed seed (the same cases on
//! every run and machine). No input may panic; every refusal must be a typed error whose
//! message names the file and a field (`field `…``); every accepted scene must set up.
//!
//! The mutations are those a user or a broken tool makes: numbers replaced by edge values
//! (0, −0, nan, ±inf, ±1e308, 5e-324, huge integers), keys deleted or duplicated, values of
//! another type (string, array, table, boolean), strings emptied or made long, table headers
//! removed, the text truncated anywhere, and random bytes injected (not always UTF-8).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use sphsolid::error::Error;
use sphsolid::scene::{self, geometry};
use std::path::{Path, PathBuf};

/// Cases per run: ≥ 2000 (the floor), ~10 s in the test profile. A deeper search:
/// `SPHSOLID_FUZZ_CASES=50000 SPHSOLID_FUZZ_SEED=7 cargo test --test integration scene_fuzz::`.
const CASES: u32 = 2500;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Accepted scenes up to this many particles also go through `Simulation::new` (neighbour
/// lists, first accelerations): milliseconds each. Larger ones are only validated.
const SETUP_MAX_PARTICLES: usize = 5000;

/// Values put in place of a number. No metre-sized ones: a 1 m side at a 1 mm spacing is a
/// valid scene of up to 1e8 particles, whose validation rightly takes seconds (the resource
/// estimate is issue 13's item 4), so the fuzz would spend its minute filling lattices.
const EDGE_VALUES: &[&str] = &[
    "0",
    "-0",
    "0.0",
    "-0.0",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "5e-324",
    "1e-300",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999",
    "-1",
    "0.05",
    "-0.5",
    "1e-3",
    "7",
    "\"3\"",
    "[1]",
    "{ a = 1 }",
    "true",
    "''",
];

/// Values put in place of a whole value (any type).
const SWAP_VALUES: &[&str] =
    &["\"x\"", "\"\"", "[]", "[1, 2, 3]", "[\"a\"]", "{}", "{ type = \"box\" }", "1", "-2.5", "false", "1979-05-27"];

/// Values put in place of a string.
const STRING_VALUES: &[&str] = &["", " ", "a/b", ".hidden", "é ß 漢字", "\\u0000", "cubic_spline", "box", "none"];

#[derive(Clone, Debug)]
enum TextOp {
    /// The k-th number (mod their count) becomes `EDGE_VALUES[v]`.
    Number(usize, usize),
    /// The k-th `key = value` line is deleted.
    DeleteKey(usize),
    /// The k-th `key = value` line is written twice.
    DuplicateKey(usize),
    /// The value of the k-th `key = value` line becomes `SWAP_VALUES[v]`.
    SwapType(usize, usize),
    /// The k-th string becomes `STRING_VALUES[v]` (or, past their end, 300 characters).
    String(usize, usize),
    /// The k-th table header (`[…]` or `[[…]]`) is deleted.
    DeleteHeader(usize),
}

#[derive(Clone, Debug)]
enum ByteOp {
    None,
    /// Cut at this fraction of the length.
    Truncate(f64),
    /// These bytes inserted at this fraction of the length.
    Inject(f64, Vec<u8>),
}

fn text_op() -> impl Strategy<Value = TextOp> {
    let k = 0..1000usize;
    prop_oneof![
        4 => (k.clone(), 0..EDGE_VALUES.len()).prop_map(|(k, v)| TextOp::Number(k, v)),
        1 => k.clone().prop_map(TextOp::DeleteKey),
        1 => k.clone().prop_map(TextOp::DuplicateKey),
        2 => (k.clone(), 0..SWAP_VALUES.len()).prop_map(|(k, v)| TextOp::SwapType(k, v)),
        1 => (k.clone(), 0..STRING_VALUES.len() + 1).prop_map(|(k, v)| TextOp::String(k, v)),
        1 => k.prop_map(TextOp::DeleteHeader),
    ]
}

fn byte_op() -> impl Strategy<Value = ByteOp> {
    prop_oneof![
        6 => Just(ByteOp::None),
        1 => (0.0..1.0f64).prop_map(ByteOp::Truncate),
        1 => (0.0..1.0f64, proptest::collection::vec(any::<u8>(), 1..8)).prop_map(|(at, b)| ByteOp::Inject(at, b)),
    ]
}

/// The part of a line before its comment (a `#` outside a string).
fn code_end(line: &str) -> usize {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return i,
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            _ => {}
        }
    }
    line.len()
}

/// A byte range `start..end` of the text.
type Span = (usize, usize);

/// Byte ranges in `text` of numbers and of string contents (outside comments).
fn tokens(text: &str) -> (Vec<Span>, Vec<Span>) {
    let (mut numbers, mut strings) = (Vec::new(), Vec::new());
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let code = &line[..code_end(line)];
        let b = code.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let c = b[i];
            if c == b'"' {
                let end = code[i + 1..].find('"').map_or(b.len(), |j| i + 1 + j);
                strings.push((start + i + 1, start + end));
                i = end + 1;
                continue;
            }
            let prev = if i == 0 { b' ' } else { b[i - 1] };
            let starts = c.is_ascii_digit() || ((c == b'-' || c == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
            if starts && matches!(prev, b' ' | b'=' | b'[' | b',' | b'{' | b'\t') {
                let mut j = i + 1;
                while j < b.len() && (b[j].is_ascii_digit() || b"._eE+-".contains(&b[j])) {
                    j += 1;
                }
                numbers.push((start + i, start + j));
                i = j;
                continue;
            }
            i += 1;
        }
        start += line.len();
    }
    (numbers, strings)
}

fn apply(text: &str, op: &TextOp) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let key_lines: Vec<usize> = (0..lines.len())
        .filter(|&i| !lines[i].trim_start().starts_with(['#', '[']) && lines[i][..code_end(lines[i])].contains('='))
        .collect();
    let headers: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].trim_start().starts_with('[')).collect();
    let replace = |(a, b): Span, with: &str| format!("{}{with}{}", &text[..a], &text[b..]);
    let (numbers, strings) = tokens(text);
    let pick = |list: &[usize], k: usize| if list.is_empty() { None } else { Some(list[k % list.len()]) };
    match *op {
        TextOp::Number(k, v) if !numbers.is_empty() => replace(numbers[k % numbers.len()], EDGE_VALUES[v]),
        TextOp::String(k, v) if !strings.is_empty() => {
            let long = "x".repeat(300);
            replace(strings[k % strings.len()], STRING_VALUES.get(v).copied().unwrap_or(&long))
        }
        TextOp::DeleteKey(k) | TextOp::DuplicateKey(k) | TextOp::SwapType(k, _) | TextOp::DeleteHeader(k) => {
            let target = if matches!(op, TextOp::DeleteHeader(_)) { pick(&headers, k) } else { pick(&key_lines, k) };
            let Some(i) = target else { return text.to_string() };
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            match *op {
                TextOp::DeleteKey(_) | TextOp::DeleteHeader(_) => out[i].clear(),
                TextOp::DuplicateKey(_) => out[i] = format!("{}{}", lines[i], lines[i]),
                TextOp::SwapType(_, v) => {
                    let eq = lines[i].find('=').unwrap();
                    out[i] = format!("{}= {}\n", &lines[i][..eq], SWAP_VALUES[v]);
                }
                _ => unreachable!(),
            }
            out.concat()
        }
        _ => text.to_string(),
    }
}

fn mutate(text: &str, ops: &[TextOp], bytes: &ByteOp) -> Vec<u8> {
    let text = ops.iter().fold(text.to_string(), |t, op| apply(&t, op));
    let mut b = text.into_bytes();
    match bytes {
        ByteOp::None => {}
        ByteOp::Truncate(f) => b.truncate((f * b.len() as f64) as usize),
        ByteOp::Inject(f, extra) => {
            let at = (f * b.len() as f64) as usize;
            b.splice(at..at, extra.iter().copied());
        }
    }
    b
}

/// The shipped scenes small enough to validate in milliseconds (not the 100 k-particle bench).
fn shipped() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with("bench_3d"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().to_string(), std::fs::read_to_string(&p).unwrap()))
        .collect();
    out.sort();
    out
}

/// The property: no panic (the runner fails the case on one), a field-naming refusal, and an
/// accepted scene that sets up.
fn check(file: &Path, bytes: &[u8], accepted: &mut bool) -> Result<(), TestCaseError> {
    let shown_file = file.display().to_string();
    let result = scene::parse_bytes(bytes, file);
    *accepted = result.is_ok();
    match result {
        Err(e) => {
            let shown = e.to_string();
            prop_assert!(matches!(e, Error::Scene { .. } | Error::UnstableTimeStep { .. }), "not a scene error: {shown}");
            prop_assert!(shown.starts_with(&format!("{shown_file}: field `")), "does not name the file and a field: {shown}");
            prop_assert!(shown.len() < 4000, "{} characters: {shown}", shown.len());
            if let Error::Scene { field, message, .. } = &e {
                prop_assert!(!field.is_empty() && !message.trim().is_empty(), "empty field or message: {shown}");
                prop_assert!(!message.trim_end().ends_with(':'), "a message ending in a colon: {shown}");
            }
        }
        Ok(s) => {
            let n: f64 = s.bodies.iter().map(|b| geometry::estimated_count(&b.shape, b.spacing, s.dimension)).sum();
            if n <= SETUP_MAX_PARTICLES as f64 {
                let setup = match s.dimension {
                    2 => sphsolid::Simulation::<2>::new(&s).map(|_| ()),
                    _ => sphsolid::Simulation::<3>::new(&s).map(|_| ()),
                };
                prop_assert!(setup.is_ok(), "validated but refused at set-up: {}", setup.unwrap_err());
            }
        }
    }
    Ok(())
}

#[test]
fn mutated_scenes_never_panic_and_every_refusal_names_its_field() {
    let scenes = shipped();
    assert!(scenes.len() >= 10, "{} shipped scenes", scenes.len());
    let cases: u32 = env_or("SPHSOLID_FUZZ_CASES", CASES);
    let seed: u8 = env_or("SPHSOLID_FUZZ_SEED", 13);
    let config = Config { cases, failure_persistence: None, max_shrink_iters: 2000, ..Config::default() };
    // A fixed seed: the same cases everywhere (a failure reproduces by running the test again).
    let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]));
    let strategy = (0..scenes.len(), proptest::collection::vec(text_op(), 0..4), byte_op());
    let t0 = std::time::Instant::now();
    let stats = std::cell::RefCell::new([0usize; 2]);
    let result = runner.run(&strategy, |(i, ops, bytes)| {
        let (name, text) = &scenes[i];
        let file = PathBuf::from(format!("fuzz/{name}"));
        let mutated = mutate(text, &ops, &bytes);
        let mut accepted = false;
        let r = check(&file, &mutated, &mut accepted);
        stats.borrow_mut()[accepted as usize] += 1;
        r
    });
    let [refused, accepted] = *stats.borrow();
    eprintln!("{cases} cases (seed {seed}) in {:.1} s: {refused} refused, {accepted} accepted", t0.elapsed().as_secs_f64());
    if let Err(e) = result {
        panic!("{e}");
    }
    // The mutations must exercise both paths (else the generator is broken).
    assert!(refused > cases as usize / 10 && accepted > cases as usize / 20, "{refused} refused, {accepted} accepted");
}

/// The mutation helpers find what they edit (else the fuzz would test the unmutated scenes).
#[test]
fn the_mutations_edit_the_text() {
    let text = "a = 1 # 2\nb = [0.5, -3e2]\n[t]\nc = \"x#\"\n";
    let (numbers, strings) = tokens(text);
    let got: Vec<&str> = numbers.iter().map(|&(a, b)| &text[a..b]).collect();
    assert_eq!(got, ["1", "0.5", "-3e2"]);
    assert_eq!(strings.iter().map(|&(a, b)| &text[a..b]).collect::<Vec<_>>(), ["x#"]);
    assert_eq!(apply(text, &TextOp::Number(1, 1)), "a = 1 # 2\nb = [-0, -3e2]\n[t]\nc = \"x#\"\n");
    assert_eq!(apply(text, &TextOp::DeleteKey(1)), "a = 1 # 2\n[t]\nc = \"x#\"\n");
    assert_eq!(apply(text, &TextOp::SwapType(2, 3)), "a = 1 # 2\nb = [0.5, -3e2]\n[t]\nc = [1, 2, 3]\n");
    assert_eq!(apply(text, &TextOp::DeleteHeader(0)), "a = 1 # 2\nb = [0.5, -3e2]\nc = \"x#\"\n");
}
