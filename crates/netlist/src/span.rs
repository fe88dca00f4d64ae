//! Source files, byte spans and line:column lookup.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Identifies one file in a [`SourceMap`] (index into [`SourceMap::files`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct FileId(pub u32);

/// A byte range `start..end` in one source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Span {
    /// The file the range lies in.
    pub file: FileId,
    /// Byte offset of the first byte.
    pub start: usize,
    /// Byte offset one past the last byte.
    pub end: usize,
}

/// A value together with the span of the source text it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned<T> {
    /// The value.
    pub value: T,
    /// Where it was written.
    pub span: Span,
}

impl<T> Spanned<T> {
    /// Wraps `value` with `span`.
    pub fn new(value: T, span: Span) -> Self {
        Spanned { value, span }
    }
}

impl Span {
    /// Creates a span.
    pub fn new(file: FileId, start: usize, end: usize) -> Self {
        Span { file, start, end }
    }

    /// Length in bytes.
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.start)
    }

    /// True for a zero-width span.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// For a span covering a string literal (`"..."` or `r#"..."#`), maps a byte offset into the
    /// *decoded* string content to the span of the corresponding source character (accounting for
    /// the opening quote and escape sequences). Offsets past the end map to the closing quote.
    ///
    /// The compiler uses this to point expression parse errors at the right column.
    pub fn offset_within_string(&self, sources: &SourceMap, offset: usize) -> Span {
        let text = sources.text(self.file);
        let (a, b) = lit_offset(text.get(self.start..self.end).unwrap_or(""), offset);
        Span::new(self.file, self.start + a, self.start + b)
    }

    /// Like [`Span::offset_within_string`] for a range `start..end` of the decoded content.
    pub fn range_within_string(&self, sources: &SourceMap, start: usize, end: usize) -> Span {
        let a = self.offset_within_string(sources, start);
        if end <= start + 1 {
            return a;
        }
        let b = self.offset_within_string(sources, end - 1);
        Span::new(self.file, a.start, b.end.max(a.end))
    }
}

/// Relative byte range, within the literal source `lit` (quotes included), of the source character
/// holding decoded content byte `offset`.
pub(crate) fn lit_offset(lit: &str, offset: usize) -> (usize, usize) {
    let (open, raw) = string_open_len(lit);
    let mut decoded = 0usize;
    let mut i = open;
    let close = lit
        .len()
        .saturating_sub(if raw { open.saturating_sub(1) } else { 1 })
        .max(open.min(lit.len()));
    while i < close {
        let Some(rest) = lit.get(i..) else {
            i += 1;
            continue;
        };
        let (raw_len, dec_len) = if !raw && rest.starts_with('\\') {
            escape_len(rest)
        } else {
            let c = rest.chars().next().map(|c| c.len_utf8()).unwrap_or(1);
            (c, c)
        };
        if decoded + dec_len > offset {
            return (i, (i + raw_len).min(lit.len()));
        }
        decoded += dec_len;
        i += raw_len;
    }
    let p = close.min(lit.len());
    (p, (p + 1).min(lit.len()).max(p))
}

/// Length of the opening delimiter of a string literal, and whether it is raw.
fn string_open_len(lit: &str) -> (usize, bool) {
    if let Some(rest) = lit.strip_prefix('r') {
        let hashes = rest.bytes().take_while(|&b| b == b'#').count();
        (2 + hashes, true)
    } else {
        (1.min(lit.len()), false)
    }
}

/// (source bytes, decoded bytes) of the escape sequence at the start of `s` (which starts with `\`).
pub(crate) fn escape_len(s: &str) -> (usize, usize) {
    let b = s.as_bytes();
    match b.get(1) {
        Some(b'u') => {
            // \u{XXXX}
            let end = s.find('}').map(|e| e + 1).unwrap_or(s.len().min(2));
            let dec = s
                .get(3..end.saturating_sub(1))
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .and_then(char::from_u32)
                .map(|c| c.len_utf8())
                .unwrap_or(1);
            (end.max(2), dec)
        }
        Some(b'x') => (4.min(s.len()), 1),
        Some(c) => {
            let l = s[1..].chars().next().map(|c| c.len_utf8()).unwrap_or(1);
            let _ = c;
            (1 + l, 1)
        }
        None => (1, 1),
    }
}

/// One loaded source file.
#[derive(Clone)]
pub struct SourceFile {
    /// Path as displayed in diagnostics (relative to the workspace root or as given).
    pub name: String,
    /// Path used to read the file (may be absolute); equal to `name` for in-memory files.
    pub path: PathBuf,
    /// Full text.
    pub text: String,
    /// Byte offsets of the line starts, found on first use: only diagnostics need them, and
    /// scanning a large generated file for them cost a few percent of loading it.
    line_starts: OnceLock<Vec<usize>>,
}

impl fmt::Debug for SourceFile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SourceFile")
            .field("name", &self.name)
            .field("path", &self.path)
            .field("text", &self.text)
            .field("line_starts", &self.line_starts())
            .finish()
    }
}

impl SourceFile {
    /// Creates a source file record.
    pub fn new(name: impl Into<String>, path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        SourceFile {
            name: name.into(),
            path: path.into(),
            text: text.into(),
            line_starts: OnceLock::new(),
        }
    }

    fn line_starts(&self) -> &[usize] {
        self.line_starts.get_or_init(|| {
            let mut starts = vec![0];
            starts.extend(self.text.match_indices('\n').map(|(i, _)| i + 1));
            starts
        })
    }

    /// 1-based (line, column) of a byte offset; the column counts characters.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line_starts = self.line_starts();
        let line = line_starts.partition_point(|&s| s <= offset).max(1) - 1;
        let ls = line_starts[line];
        let col = self
            .text
            .get(ls..offset)
            .map(|s| s.chars().count())
            .unwrap_or(offset - ls);
        (line + 1, col + 1)
    }

    /// Text of 1-based line `line` without its newline (empty if out of range).
    pub fn line_text(&self, line: usize) -> &str {
        let line_starts = self.line_starts();
        if line == 0 || line > line_starts.len() {
            return "";
        }
        let s = line_starts[line - 1];
        let e = line_starts
            .get(line)
            .map(|&e| e - 1)
            .unwrap_or(self.text.len());
        self.text.get(s..e).unwrap_or("").trim_end_matches('\r')
    }

    /// Byte offset of 1-based `line`, `col` (column counted in characters), clamped to the text.
    pub fn offset_of(&self, line: usize, col: usize) -> usize {
        let line_starts = self.line_starts();
        if line == 0 || line_starts.is_empty() {
            return 0;
        }
        let Some(&ls) = line_starts.get(line - 1) else {
            return self.text.len();
        };
        let rest = &self.text[ls..];
        let mut off = ls;
        for (n, (i, c)) in rest.char_indices().enumerate() {
            if n + 1 >= col || c == '\n' {
                return ls + i;
            }
            off = ls + i + c.len_utf8();
        }
        off
    }
}

/// All source files of a netlist.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    /// Files, indexed by [`FileId`].
    pub files: Vec<SourceFile>,
}

impl SourceMap {
    /// An empty source map.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file and returns its id.
    pub fn add(
        &mut self,
        name: impl Into<String>,
        path: impl AsRef<Path>,
        text: impl Into<String>,
    ) -> FileId {
        let id = FileId(self.files.len() as u32);
        self.files
            .push(SourceFile::new(name, path.as_ref().to_path_buf(), text));
        id
    }

    /// The id the next [`SourceMap::add`] will return.
    pub(crate) fn next_id(&self) -> FileId {
        FileId(self.files.len() as u32)
    }

    /// The file with id `id`, if any.
    pub fn get(&self, id: FileId) -> Option<&SourceFile> {
        self.files.get(id.0 as usize)
    }

    /// Display name of a file (`"<unknown>"` for a bad id).
    pub fn name(&self, id: FileId) -> &str {
        self.get(id).map(|f| f.name.as_str()).unwrap_or("<unknown>")
    }

    /// Text of a file (empty for a bad id).
    pub fn text(&self, id: FileId) -> &str {
        self.get(id).map(|f| f.text.as_str()).unwrap_or("")
    }

    /// 1-based (line, column) of the start of `span`.
    pub fn line_col(&self, span: Span) -> (usize, usize) {
        self.get(span.file)
            .map(|f| f.line_col(span.start))
            .unwrap_or((1, 1))
    }

    /// Source text covered by `span` (empty if out of range).
    pub fn snippet(&self, span: Span) -> &str {
        self.text(span.file).get(span.start..span.end).unwrap_or("")
    }

    /// `file:line:col` of the start of `span`.
    pub fn location(&self, span: Span) -> String {
        let (l, c) = self.line_col(span);
        format!("{}:{}:{}", self.name(span.file), l, c)
    }
}
