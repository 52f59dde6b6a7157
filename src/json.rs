//! Pretty-printed JSON text: the layout of `serde_json::to_string_pretty`
//! (two-space indentation, one value or key per line, `": "` after a key),
//! byte for byte, written by a formatter that puts each line break and its
//! indentation down in one write instead of one write per level (the
//! matrices of `lmi.json` sit ten levels deep, one number per line).

use serde::Serialize;
use serde_json::ser::Formatter;
use std::io;

/// Levels of indentation [`LINE_BREAK`] covers; deeper lines are indented
/// level by level.
const MAX_DEPTH: usize = 32;

/// `,\n` and the indentation of [`MAX_DEPTH`] levels: a line break before a
/// value is a slice of it.
const LINE_BREAK: [u8; 2 + 2 * MAX_DEPTH] = {
    let mut text = [b' '; 2 + 2 * MAX_DEPTH];
    text[0] = b',';
    text[1] = b'\n';
    text
};

/// serde_json's `PrettyFormatter` with an indent of two spaces, its state
/// and output exactly, starting `depth` levels down.
struct Pretty {
    depth: usize,
    has_value: bool,
}

impl Pretty {
    /// A line break (after a comma when `comma`) and the current level's
    /// indentation.
    fn line_break<W: ?Sized + io::Write>(&self, writer: &mut W, comma: bool) -> io::Result<()> {
        let start = usize::from(!comma);
        if self.depth <= MAX_DEPTH {
            return writer.write_all(&LINE_BREAK[start..2 + 2 * self.depth]);
        }
        writer.write_all(&LINE_BREAK[start..2])?;
        for _ in 0..self.depth {
            writer.write_all(b"  ")?;
        }
        Ok(())
    }

    fn begin<W: ?Sized + io::Write>(&mut self, writer: &mut W, bracket: &[u8]) -> io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        writer.write_all(bracket)
    }

    fn end<W: ?Sized + io::Write>(&mut self, writer: &mut W, bracket: &[u8]) -> io::Result<()> {
        self.depth -= 1;
        if self.has_value {
            self.line_break(writer, false)?;
        }
        writer.write_all(bracket)
    }
}

impl Formatter for Pretty {
    fn begin_array<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.begin(writer, b"[")
    }

    fn end_array<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.end(writer, b"]")
    }

    fn begin_array_value<W: ?Sized + io::Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> io::Result<()> {
        self.line_break(writer, !first)
    }

    fn end_array_value<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }

    fn begin_object<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.begin(writer, b"{")
    }

    fn end_object<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.end(writer, b"}")
    }

    fn begin_object_key<W: ?Sized + io::Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> io::Result<()> {
        self.line_break(writer, !first)
    }

    fn begin_object_value<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        writer.write_all(b": ")
    }

    fn end_object_value<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

/// Appends `value` pretty-printed as if it sat `depth` levels down in a
/// document (every line but the first indented by `depth` more levels);
/// `null` when it does not serialise (a map with non-string keys).
pub fn push_pretty(out: &mut String, value: &impl Serialize, depth: usize) {
    let mut bytes = Vec::with_capacity(4096);
    let mut serializer = serde_json::Serializer::with_formatter(
        &mut bytes,
        Pretty {
            depth,
            has_value: false,
        },
    );
    match value.serialize(&mut serializer) {
        // serde_json writes UTF-8 only.
        Ok(()) => match String::from_utf8(bytes) {
            Ok(text) if out.is_empty() => *out = text,
            Ok(text) => out.push_str(&text),
            Err(_) => out.push_str("null"),
        },
        Err(_) => out.push_str("null"),
    }
}

/// `value` as `serde_json::to_string_pretty` writes it, with a final
/// newline; `null` when it does not serialise.
pub fn pretty_text(value: &impl Serialize) -> String {
    let mut text = String::new();
    push_pretty(&mut text, value, 0);
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The text of serde_json's own pretty printer, `depth` levels down.
    fn serde_pretty(value: &serde_json::Value, depth: usize) -> String {
        let text = serde_json::to_string_pretty(value).expect("a value serialises");
        text.replace('\n', &format!("\n{}", "  ".repeat(depth)))
    }

    #[test]
    fn writes_serde_jsons_pretty_layout() {
        let mut deep = json!(1.5);
        for level in 0..40 {
            deep = if level % 2 == 0 {
                json!([deep, [], {}, level])
            } else {
                json!({"k": deep, "empty": [], "s": "a\"b\n"})
            };
        }
        let values = [
            json!(null),
            json!([]),
            json!({}),
            json!([[]]),
            json!([{}, {"a": []}]),
            json!({"a": [1, 2.5, -0.0], "b": {"c": null, "d": [[1], [2, 3]]}, "e": "x"}),
            deep,
        ];
        for value in &values {
            for depth in [0, 1, 3] {
                let mut text = String::new();
                push_pretty(&mut text, value, depth);
                assert_eq!(text, serde_pretty(value, depth), "{value} at depth {depth}");
            }
            assert_eq!(pretty_text(value), serde_pretty(value, 0) + "\n");
        }
    }

    #[test]
    fn appends_to_text_already_written() {
        let mut text = "\"a\": ".to_owned();
        push_pretty(&mut text, &json!([1]), 1);
        assert_eq!(text, "\"a\": [\n    1\n  ]");
    }
}
