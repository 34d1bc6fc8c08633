//! Scene text into the raw [`super::schema`] form, a refusal naming the field by its dotted path.
//!
//! The path of the key being read (`bodies[1].spacing`) is kept by `serde_path_to_error`; a
//! refusal is an [`Error::Scene`] with that path as its field and serde's message in the words
//! of a TOML file (keys, tables, arrays, numbers rather than fields, maps, sequences, f64),
//! with the line of the problem. Array indices count from 0; a key that is not a bare TOML key
//! is quoted (`materials."mild steel".density`).

use super::schema::{SceneFile, ShapeFile, ShapeTable};
use crate::error::{Error, Result};
use serde_path_to_error::{Path as FieldPath, Segment};
use std::path::Path;

/// Parses `text` (named `file` in messages) into the raw schema.
pub fn scene_file(text: &str, file: &Path) -> Result<SceneFile> {
    // Read once; only a refusal parses the text a second time, to tell a syntax error (which
    // has no meaningful path) from a wrong key or value.
    serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
        if let Err(syntax) = text.parse::<toml::Table>() {
            return syntax_error(text, file, &syntax);
        }
        let place = match e.inner().span() {
            Some(s) => {
                let (line, column) = line_column(text, s.start);
                Place::Own(line, column)
            }
            None => Place::Unknown,
        };
        refusal(file, "", e.path(), e.inner(), place, None)
    })
}

/// The refusal of text that is not TOML. The parser's own reason is kept; where it is empty
/// (a file cut after `key =`) or names the wrong thing (a missing value read as a bad string),
/// a reason in the file's terms is given.
fn syntax_error(text: &str, file: &Path, e: &toml::de::Error) -> Error {
    let start = e.span().map(|s| s.start.min(text.len()));
    let at = match start {
        Some(offset) => {
            let (line, column) = line_column(text, offset);
            format!(" (line {line}, column {column})")
        }
        None => String::new(),
    };
    let reason = e.message().trim().replace('\n', "; ");
    let reason = match start.map(|offset| missing_value(text, offset)) {
        Some(true) if reason.is_empty() => "a value is missing after `=` (is the file cut short?)".to_string(),
        Some(true) => format!("a value is missing after `=` ({reason})"),
        _ if reason.is_empty() && start.is_some_and(|o| text[o..].trim().is_empty()) => {
            "the file ends in the middle of a key or value (is it cut short?)".to_string()
        }
        _ if reason.is_empty() => "this text cannot be read as TOML".to_string(),
        _ => reason,
    };
    Error::scene(file, "(TOML syntax)", format!("not valid TOML{at}: {reason}"))
}

/// Whether the error at byte `offset` is a key with `=` and nothing after it on its line.
fn missing_value(text: &str, offset: usize) -> bool {
    // Offsets from the parser are at character boundaries; guard anyway.
    let (Some(before), Some(after)) = (text.get(..offset), text.get(offset..)) else { return false };
    let line_before = before.rsplit('\n').next().unwrap_or("");
    let rest_of_line = after.split('\n').next().unwrap_or("");
    let rest = rest_of_line.split('#').next().unwrap_or("");
    line_before.trim_end().ends_with('=') && rest.trim().is_empty()
}

/// Reads the shape table of the body at `at` (`bodies[1]`) into its type.
pub fn shape(table: &ShapeTable, at: &str, text: &str, file: &Path) -> Result<ShapeFile> {
    table.read().map_err(|e| {
        // The shape is read from a copy of its table: the place known is that of the table.
        let place = Place::Table(line_column(text, table.offset()).0);
        let context = e.kind.map(|k| format!("type = \"{}\"", k.name()));
        refusal(file, &format!("{at}.shape"), e.error.path(), e.error.inner(), place, context)
    })
}

/// Where in the text a refusal is.
#[derive(Clone, Copy)]
enum Place {
    Unknown,
    /// Line and column of the offending key or value (for a missing key: of its table).
    Own(usize, usize),
    /// Line of the table holding the offending key.
    Table(usize),
}

/// The refusal for serde's error `e` at `path` below `prefix`, at `place` in the text;
/// `context` is a note on the table (its shape type).
fn refusal(file: &Path, prefix: &str, path: &FieldPath, e: &toml::de::Error, place: Place, context: Option<String>) -> Error {
    let message = e.message().trim().replace('\n', "; ");
    let mut field = dotted(prefix, path);
    let mut notes: Vec<String> = context.into_iter().collect();
    let text = if let Some(key) = backquoted_after(&message, "missing field ") {
        // serde reports a missing key from the table lacking it: name the key itself. The
        // location is that of the table (none for the top level).
        field = join(&field, &key_segment(&key));
        let nested = field.contains(['.', '[']);
        match place {
            Place::Own(line, _) | Place::Table(line) if nested => notes.push(format!("in the table at line {line}")),
            _ => {}
        }
        "required key is missing".to_string()
    } else {
        match place {
            Place::Own(line, column) => notes.push(format!("line {line}, column {column}")),
            Place::Table(line) => notes.push(format!("in the table at line {line}")),
            Place::Unknown => {}
        }
        toml_words(&message)
    };
    let field = if field.is_empty() { "(top level)".to_string() } else { field };
    let text = if notes.is_empty() { text } else { format!("{text} ({})", notes.join(", ")) };
    Error::scene(file, field, text)
}

/// The dotted path of `path` below `prefix`.
fn dotted(prefix: &str, path: &FieldPath) -> String {
    let mut out = prefix.to_string();
    for segment in path {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            // The value inside toml's `Spanned` wrapper of a shape table.
            Segment::Map { key } if key.starts_with("$__") => {}
            Segment::Map { key } | Segment::Enum { variant: key } => out = join(&out, &key_segment(key)),
            Segment::Unknown => out = join(&out, "?"),
        }
    }
    out
}

/// serde's Rust-flavoured wording in the terms of a TOML file.
fn toml_words(message: &str) -> String {
    let m = if let Some(rest) = message.strip_prefix("unknown field") {
        // "unknown field `x`, expected one of `a`, `b`" / "expected `a` or `b`" / "there are no fields".
        format!("unknown key{rest}")
            .replacen(", expected one of ", "; allowed keys: ", 1)
            .replacen(", expected ", "; allowed keys: ", 1)
            .replacen(", there are no fields", "; this table takes no keys", 1)
    } else if let Some(rest) = message.strip_prefix("unknown variant") {
        // A name not among a model's names: "unknown variant `x`, expected `a` or `b`".
        format!("unknown value{rest}").replacen(", expected one of ", "; allowed values: ", 1).replacen(
            ", expected ",
            "; allowed values: ",
            1,
        )
    } else {
        message.to_string()
    };
    let mut m = m
        .replace("expected i64", "expected an integer")
        .replace("expected f64", "expected a number")
        .replace("expected a sequence", "expected an array")
        .replace("expected a map", "expected a table")
        .replace("invalid type: sequence", "invalid type: array")
        .replace("invalid type: map", "invalid type: table")
        .replace("floating point", "number")
        // A model name given as a number or array (toml's own words, from the file and from a
        // shape's table).
        .replace("wanted string or table", "invalid type, expected a string")
        .replace("invalid type: unit variant, expected string only", "invalid type, expected a string");
    // "expected struct RunFile" → "expected a table"
    while let Some(i) = m.find("expected struct ") {
        let rest = &m[i + "expected struct ".len()..];
        let end = rest.find(|c: char| !c.is_alphanumeric()).unwrap_or(rest.len());
        m = format!("{}expected a table{}", &m[..i], &rest[end..]);
    }
    m
}

/// A table key as written in a dotted path: bare if it is a bare TOML key (letters, digits,
/// `_`, `-`), else quoted (`materials."mild steel".density`).
pub fn key_segment(name: &str) -> String {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        name.to_string()
    } else {
        format!("\"{}\"", name.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The text between the first pair of backquotes following `prefix` in `message`.
fn backquoted_after(message: &str, prefix: &str) -> Option<String> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    let rest = rest.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}

/// 1-based (line, column) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_quoted_when_needed() {
        assert_eq!(key_segment("steel"), "steel");
        assert_eq!(key_segment("mild steel"), "\"mild steel\"");
    }

    #[test]
    fn serde_words_become_toml_words() {
        assert_eq!(toml_words("unknown field `x`, expected `a` or `b`"), "unknown key `x`; allowed keys: `a` or `b`");
        assert_eq!(toml_words("unknown variant `q`, expected one of `a`, `b`, `c`"), "unknown value `q`; allowed values: `a`, `b`, `c`");
        assert_eq!(toml_words("invalid type: string \"3\", expected i64"), "invalid type: string \"3\", expected an integer");
        assert_eq!(toml_words("invalid type: integer `5`, expected struct RunFile"), "invalid type: integer `5`, expected a table");
    }
}
