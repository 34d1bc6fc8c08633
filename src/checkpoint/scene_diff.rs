//! What changed between the scene a checkpoint was written for and the scene given now: the
//! dotted paths of the values that differ (`run.end_time`, `bodies[1].spacing`), each with its
//! old and new value, for the refusal message.

use toml::{Table, Value};

/// Most changes listed; the rest are counted.
const MAX_LISTED: usize = 8;

/// Longest value shown in a change.
const MAX_VALUE_CHARS: usize = 40;

/// The changes from `old` to `new` (both canonical scene texts), e.g.
/// `run.end_time (0.0001 → 0.0002)`, `bodies[2] (added)`.
pub fn differences(old: &str, new: &str) -> Vec<String> {
    let (Ok(a), Ok(b)) = (old.parse::<Table>(), new.parse::<Table>()) else {
        return vec!["its text (not comparable)".into()];
    };
    let mut out = Vec::new();
    diff_tables("", &a, &b, &mut out);
    if out.is_empty() {
        out.push("its text".into());
    }
    let n = out.len();
    if n > MAX_LISTED {
        out.truncate(MAX_LISTED);
        out.push(format!("and {} more", n - MAX_LISTED));
    }
    out
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn diff_tables(prefix: &str, a: &Table, b: &Table, out: &mut Vec<String>) {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    for k in keys {
        let path = join(prefix, k);
        match (a.get(k), b.get(k)) {
            (Some(x), Some(y)) => diff_values(&path, x, y, out),
            (Some(_), None) => out.push(format!("{path} (removed)")),
            (None, Some(y)) => out.push(format!("{path} (added: {})", short(y))),
            (None, None) => {}
        }
    }
}

fn diff_values(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Table(x), Value::Table(y)) => diff_tables(path, x, y, out),
        // Arrays of tables (bodies, boundaries, probes): element by element.
        (Value::Array(x), Value::Array(y)) if x.iter().chain(y).all(Value::is_table) => {
            for i in 0..x.len().max(y.len()) {
                let p = format!("{path}[{i}]");
                match (x.get(i), y.get(i)) {
                    (Some(u), Some(v)) => diff_values(&p, u, v, out),
                    (Some(_), None) => out.push(format!("{p} (removed)")),
                    (None, Some(_)) => out.push(format!("{p} (added)")),
                    (None, None) => {}
                }
            }
        }
        _ if a != b => out.push(format!("{path} ({} → {})", short(a), short(b))),
        _ => {}
    }
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() <= MAX_VALUE_CHARS {
        s
    } else {
        format!("{}…", s.chars().take(MAX_VALUE_CHARS).collect::<String>())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_changed_paths() {
        let old = "name = \"a\"\n[run]\nend_time = 1e-4\n[[bodies]]\nspacing = 1e-3\n[[bodies]]\nspacing = 2e-3\n";
        let new = "name = \"a\"\n[run]\nend_time = 2e-4\n[[bodies]]\nspacing = 1e-3\n[[bodies]]\nspacing = 1e-3\n[sph]\nskin = 0.2\n";
        let d = differences(old, new);
        assert_eq!(d, ["bodies[1].spacing (0.002 → 0.001)", "run.end_time (0.0001 → 0.0002)", "sph (added: { skin = 0.2 })"]);
        assert!(differences(old, old).iter().all(|s| s == "its text"));
    }
}
