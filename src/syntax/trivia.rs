//! A small scanner for what the grammar treats as trivia, shared by the
//! checks that run before or beside pest: the nesting pre-check, the
//! trimming of spans, and the "unclosed block" hint of syntax errors.
//! It splits source text into comments, string literals, whitespace and
//! other characters, exactly as the grammar delimits them.

use std::ops::Range;

/// What a piece of source text is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Piece {
    /// `// ...` to the end of the line, or `/* ... */`.
    Comment,
    /// `"..."` (an unterminated one ends at the end of the line).
    String,
    /// A space, tab or line break.
    Whitespace,
    /// Any other character; its first byte.
    Code(u8),
}

/// The pieces of `text`, in order, with their byte ranges.
pub(crate) fn pieces(text: &str) -> Pieces<'_> {
    Pieces { text, at: 0 }
}

/// Iterator of [`pieces`].
pub(crate) struct Pieces<'a> {
    text: &'a str,
    at: usize,
}

impl Iterator for Pieces<'_> {
    type Item = (Range<usize>, Piece);

    fn next(&mut self) -> Option<Self::Item> {
        let bytes = self.text.as_bytes();
        let start = self.at;
        let first = *bytes.get(start)?;
        let until = |from: usize, stop: &dyn Fn(usize) -> bool| {
            let mut i = from;
            while i < bytes.len() && !stop(i) {
                i += 1;
            }
            i
        };
        let (end, piece) = match first {
            b' ' | b'\t' | b'\r' | b'\n' => (start + 1, Piece::Whitespace),
            b'/' if bytes.get(start + 1) == Some(&b'/') => (
                until(start, &|i| bytes[i] == b'\n' || bytes[i] == b'\r'),
                Piece::Comment,
            ),
            b'/' if bytes.get(start + 1) == Some(&b'*') => {
                let close = until(start + 2, &|i| {
                    bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')
                });
                ((close + 2).min(bytes.len()), Piece::Comment)
            }
            b'"' => {
                let close = until(start + 1, &|i| bytes[i] == b'"' || bytes[i] == b'\n');
                let end = if bytes.get(close) == Some(&b'"') {
                    close + 1
                } else {
                    close
                };
                (end, Piece::String)
            }
            other => {
                let width = self.text[start..].chars().next().map_or(1, char::len_utf8);
                (start + width, Piece::Code(other))
            }
        };
        self.at = end;
        Some((start..end, piece))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_comments_strings_and_code() {
        let text = "a // b (\n\"c ( d\" /* e ) */ é";
        let kinds: Vec<Piece> = pieces(text).map(|(_, p)| p).collect();
        assert_eq!(
            kinds,
            [
                Piece::Code(b'a'),
                Piece::Whitespace,
                Piece::Comment,
                Piece::Whitespace,
                Piece::String,
                Piece::Whitespace,
                Piece::Comment,
                Piece::Whitespace,
                Piece::Code(0xc3),
            ]
        );
        let covered: usize = pieces(text).map(|(r, _)| r.len()).sum();
        assert_eq!(covered, text.len());
    }

    #[test]
    fn unterminated_pieces_end_at_the_line_or_the_file() {
        let pieces: Vec<(Range<usize>, Piece)> = pieces("\"open\n/* never").collect();
        assert_eq!(pieces[0], (0..5, Piece::String));
        assert_eq!(pieces[2], (6..14, Piece::Comment));
    }
}
