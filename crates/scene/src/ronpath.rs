//! Finding fields in RON source text: the position of a field path, and the field path at a position.
//!
//! serde hands a deserialized value no spans, so semantic errors found after parsing (a negative σ) would have no
//! line:column. This module parses the source a second time into a small tree of byte ranges that knows RON's
//! syntax (strings, raw strings, chars, nested comments, attributes) but not the schema, and answers two queries:
//! [`locate`] (where is `lights[1].kind.outer_angle_degrees`?) and [`path_at`] (which field is at line 12 column
//! 5?, to name the field in a parser error). The parser is tolerant: on malformed input it keeps what it has read,
//! so that it can name the field a syntax error sits in. It never panics and its recursion is bounded.

use std::fmt;

/// The deepest nesting the tree follows; deeper values are skipped as leaves.
const MAX_DEPTH: usize = 96;

/// One step of a field path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seg {
    /// A named field of a struct or struct variant.
    Field(&'static str),
    /// A named field whose name is only known at run time.
    Named(String),
    /// An element of a list or tuple.
    Index(usize),
}

/// A path from the file's root to a field, such as `lights[0].kind.outer_angle_degrees`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct FieldPath(pub(crate) Vec<Seg>);

impl FieldPath {
    pub(crate) fn root() -> Self {
        Self(Vec::new())
    }

    /// This path extended by a field.
    pub(crate) fn f(&self, name: &'static str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Field(name));
        p
    }

    /// This path extended by an index.
    pub(crate) fn i(&self, index: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(index));
        p
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Field(name) if n == 0 => f.write_str(name)?,
                Seg::Named(name) if n == 0 => f.write_str(name)?,
                Seg::Field(name) => write!(f, ".{name}")?,
                Seg::Named(name) => write!(f, ".{name}")?,
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tok {
    Ident,
    Literal,
    Punct(u8),
}

#[derive(Clone, Copy, Debug)]
struct Token {
    kind: Tok,
    start: usize,
    end: usize,
}

/// Splits RON source into tokens, skipping whitespace and comments. Stops quietly at anything it cannot read.
fn tokenize(src: &str) -> Vec<Token> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            // RON block comments nest.
            let mut depth = 0usize;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c == b'"' {
            let start = i;
            i = skip_quoted(b, i, b'"');
            out.push(Token { kind: Tok::Literal, start, end: i });
        } else if c == b'\'' {
            let start = i;
            i = skip_quoted(b, i, b'\'');
            out.push(Token { kind: Tok::Literal, start, end: i });
        } else if let Some(end) = raw_string_end(b, i) {
            out.push(Token { kind: Tok::Literal, start: i, end });
            i = end;
        } else if (c == b'b') && i + 1 < b.len() && (b[i + 1] == b'"' || b[i + 1] == b'\'') {
            let start = i;
            i = skip_quoted(b, i + 1, b[i + 1]);
            out.push(Token { kind: Tok::Literal, start, end: i });
        } else if c.is_ascii_digit()
            || ((c == b'-' || c == b'+' || c == b'.')
                && b.get(i + 1).is_some_and(|n| n.is_ascii_alphanumeric() || *n == b'.'))
        {
            let start = i;
            i += 1;
            while i < b.len() {
                let d = b[i];
                let exponent_sign =
                    (d == b'+' || d == b'-') && matches!(b[i - 1], b'e' | b'E') && !src[start..i].contains("0x");
                if d.is_ascii_alphanumeric() || d == b'_' || d == b'.' || exponent_sign {
                    i += 1;
                } else {
                    break;
                }
            }
            out.push(Token { kind: Tok::Literal, start, end: i });
        } else if c == b'_' || c.is_ascii_alphabetic() || c >= 0x80 {
            let start = i;
            if b[i..].starts_with(b"r#") {
                i += 2;
            }
            while i < b.len() && (b[i] == b'_' || b[i].is_ascii_alphanumeric() || b[i] >= 0x80) {
                i += 1;
            }
            out.push(Token { kind: Tok::Ident, start, end: i });
        } else {
            out.push(Token { kind: Tok::Punct(c), start: i, end: i + 1 });
            i += 1;
        }
    }
    out
}

/// The end of a quoted literal starting at `i` (which holds the quote), or the end of the input.
fn skip_quoted(b: &[u8], mut i: usize, quote: u8) -> usize {
    i += 1;
    while i < b.len() {
        match b[i] {
            b'\\' => i += 2,
            c if c == quote => return i + 1,
            _ => i += 1,
        }
    }
    b.len()
}

/// The end of a raw string `r#"…"#` or `br#"…"#` starting at `i`, if one starts there.
fn raw_string_end(b: &[u8], i: usize) -> Option<usize> {
    let mut j = i;
    if b.get(j) == Some(&b'b') {
        j += 1;
    }
    if b.get(j) != Some(&b'r') {
        return None;
    }
    j += 1;
    let hashes = b[j..].iter().take_while(|&&c| c == b'#').count();
    j += hashes;
    if b.get(j) != Some(&b'"') {
        return None;
    }
    j += 1;
    while j < b.len() {
        if b[j] == b'"' && b[j + 1..].iter().take(hashes).filter(|&&c| c == b'#').count() == hashes {
            return Some(j + 1 + hashes);
        }
        j += 1;
    }
    Some(b.len())
}

#[derive(Debug)]
struct Entry {
    name_start: usize,
    name: String,
    value: Node,
}

#[derive(Debug)]
enum Kind {
    Leaf,
    Struct(Vec<Entry>),
    /// A parenthesised tuple, tuple struct or newtype: `(a, b)`, `Name(a)`.
    Tuple(Vec<Node>),
    /// A list `[a, b]` or a map `{k: v}` (keys and values flattened).
    List(Vec<Node>),
}

#[derive(Debug)]
struct Node {
    start: usize,
    end: usize,
    kind: Kind,
}

struct Parser<'a> {
    src: &'a str,
    toks: Vec<Token>,
    pos: usize,
}

impl Parser<'_> {
    fn peek(&self, ahead: usize) -> Option<Token> {
        self.toks.get(self.pos + ahead).copied()
    }

    fn is_punct(&self, ahead: usize, c: u8) -> bool {
        self.peek(ahead).is_some_and(|t| t.kind == Tok::Punct(c))
    }

    fn last_end(&self) -> usize {
        self.pos.checked_sub(1).and_then(|i| self.toks.get(i)).map_or(0, |t| t.end)
    }

    /// Where a value that stopped on malformed input ends: through the token it stopped at, so that an error
    /// reported there falls inside it.
    fn broken_end(&self) -> usize {
        self.peek(0).map_or_else(|| self.last_end(), |t| t.end)
    }

    /// Skips `#![…]` attributes at the top of a file.
    fn skip_attributes(&mut self) {
        while self.is_punct(0, b'#') {
            self.pos += 1;
            if self.is_punct(0, b'!') {
                self.pos += 1;
            }
            if !self.is_punct(0, b'[') {
                return;
            }
            let mut depth = 0usize;
            while let Some(t) = self.peek(0) {
                self.pos += 1;
                match t.kind {
                    Tok::Punct(b'[') => depth += 1,
                    Tok::Punct(b']') => {
                        depth = depth.saturating_sub(1);
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
            }
        }
    }

    /// Parses one value; on malformed input returns what it has, with `end` where it stopped.
    fn value(&mut self, depth: usize) -> Option<Node> {
        let t = self.peek(0)?;
        let start = t.start;
        match t.kind {
            Tok::Ident if self.is_punct(1, b'(') => {
                self.pos += 2;
                Some(self.paren_body(start, depth))
            }
            Tok::Ident | Tok::Literal => {
                self.pos += 1;
                Some(Node { start, end: t.end, kind: Kind::Leaf })
            }
            Tok::Punct(b'(') => {
                self.pos += 1;
                Some(self.paren_body(start, depth))
            }
            Tok::Punct(b'[') => {
                self.pos += 1;
                Some(self.seq_body(start, b']', depth))
            }
            Tok::Punct(b'{') => {
                self.pos += 1;
                Some(self.map_body(start, depth))
            }
            Tok::Punct(_) => None,
        }
    }

    fn paren_body(&mut self, start: usize, depth: usize) -> Node {
        let named = self.peek(0).is_some_and(|t| t.kind == Tok::Ident) && self.is_punct(1, b':');
        if !named {
            return self.seq_body(start, b')', depth);
        }
        let mut entries = Vec::new();
        while let Some(t) = self.peek(0) {
            if t.kind == Tok::Punct(b')') {
                self.pos += 1;
                return Node { start, end: t.end, kind: Kind::Struct(entries) };
            }
            if t.kind != Tok::Ident || !self.is_punct(1, b':') {
                break;
            }
            self.pos += 2;
            let name = self.src[t.start..t.end].trim_start_matches("r#").to_string();
            let value = if depth >= MAX_DEPTH { self.skip_value(depth) } else { self.value(depth + 1) };
            let Some(value) = value else {
                let end = self.last_end();
                entries.push(Entry { name_start: t.start, name, value: Node { start: end, end, kind: Kind::Leaf } });
                break;
            };
            entries.push(Entry { name_start: t.start, name, value });
            if self.is_punct(0, b',') {
                self.pos += 1;
            } else if !self.is_punct(0, b')') {
                break;
            }
        }
        let end = self.broken_end();
        Node { start, end, kind: Kind::Struct(entries) }
    }

    fn seq_body(&mut self, start: usize, close: u8, depth: usize) -> Node {
        let mut items = Vec::new();
        while let Some(t) = self.peek(0) {
            if t.kind == Tok::Punct(close) {
                self.pos += 1;
                return Node { start, end: t.end, kind: seq_kind(close, items) };
            }
            let value = if depth >= MAX_DEPTH { self.skip_value(depth) } else { self.value(depth + 1) };
            let Some(value) = value else { break };
            items.push(value);
            if self.is_punct(0, b',') {
                self.pos += 1;
            } else if !self.is_punct(0, close) {
                break;
            }
        }
        let end = self.broken_end();
        Node { start, end, kind: seq_kind(close, items) }
    }

    /// Maps are not in the schema; their entries are kept as a flat list of keys and values.
    fn map_body(&mut self, start: usize, depth: usize) -> Node {
        let mut items = Vec::new();
        while let Some(t) = self.peek(0) {
            if t.kind == Tok::Punct(b'}') {
                self.pos += 1;
                return Node { start, end: t.end, kind: Kind::List(items) };
            }
            let value = if depth >= MAX_DEPTH { self.skip_value(depth) } else { self.value(depth + 1) };
            let Some(value) = value else { break };
            items.push(value);
            if self.is_punct(0, b',') || self.is_punct(0, b':') {
                self.pos += 1;
            } else if !self.is_punct(0, b'}') {
                break;
            }
        }
        let end = self.broken_end();
        Node { start, end, kind: Kind::List(items) }
    }

    /// Skips a value without building a tree, by bracket counting.
    fn skip_value(&mut self, _depth: usize) -> Option<Node> {
        let first = self.peek(0)?;
        let mut nesting = 0usize;
        while let Some(t) = self.peek(0) {
            match t.kind {
                Tok::Punct(b'(' | b'[' | b'{') => nesting += 1,
                Tok::Punct(b')' | b']' | b'}') => {
                    if nesting == 0 {
                        break;
                    }
                    nesting -= 1;
                    if nesting == 0 {
                        self.pos += 1;
                        break;
                    }
                }
                Tok::Punct(b',') if nesting == 0 => break,
                _ => {}
            }
            self.pos += 1;
        }
        Some(Node { start: first.start, end: self.last_end(), kind: Kind::Leaf })
    }
}

fn seq_kind(close: u8, items: Vec<Node>) -> Kind {
    if close == b')' { Kind::Tuple(items) } else { Kind::List(items) }
}

/// The tree of a whole file.
pub(crate) struct Tree {
    root: Option<Node>,
}

impl Tree {
    /// Parses `src` as far as it is well formed.
    pub(crate) fn parse(src: &str) -> Self {
        let mut p = Parser { src, toks: tokenize(src), pos: 0 };
        p.skip_attributes();
        Tree { root: p.value(0) }
    }

    /// The byte offset of the field at `path`: the start of its name for struct fields, of its value for list
    /// elements. Where the path goes deeper than the file (a field left at its default), the offset of the deepest
    /// part that is there. `None` when the file has no value at all.
    pub(crate) fn locate(&self, path: &FieldPath) -> Option<usize> {
        let mut node = self.root.as_ref()?;
        let mut offset = node.start;
        for seg in &path.0 {
            let found = match seg {
                Seg::Field(name) => find_field(node, name),
                Seg::Named(name) => find_field(node, name),
                Seg::Index(i) => find_index(node, *i),
            };
            match found {
                Some((o, n)) => {
                    offset = o;
                    node = n;
                }
                None => break,
            }
        }
        Some(offset)
    }

    /// The field path at byte `offset`, as precise as the tree allows: the innermost field or element whose range
    /// holds the offset.
    pub(crate) fn path_at(&self, offset: usize) -> FieldPath {
        let mut path = FieldPath::root();
        let Some(mut node) = self.root.as_ref() else {
            return path;
        };
        loop {
            let next = match &node.kind {
                Kind::Leaf => None,
                Kind::Struct(entries) => entries
                    .iter()
                    .rev()
                    .find(|e| e.name_start <= offset && offset <= e.value.end.max(e.name_start))
                    .map(|e| (Seg::Named(e.name.clone()), &e.value)),
                Kind::Tuple(items) if items.len() == 1 && !matches!(items[0].kind, Kind::Leaf) => {
                    // A newtype wrapper such as `Some((…))` or `LookAt((…))`: transparent.
                    let item = &items[0];
                    if item.start <= offset && offset <= item.end {
                        node = item;
                        continue;
                    }
                    None
                }
                Kind::Tuple(items) | Kind::List(items) => items
                    .iter()
                    .enumerate()
                    .rev()
                    .find(|(_, n)| n.start <= offset && offset <= n.end)
                    .map(|(i, n)| (Seg::Index(i), n)),
            };
            match next {
                Some((seg, n)) => {
                    path.0.push(seg);
                    node = n;
                }
                None => return path,
            }
        }
    }
}

/// Looks for a named field in `node`, looking through one-element wrappers (`Some((…))`, `Spot((…))`).
fn find_field<'n>(mut node: &'n Node, name: &str) -> Option<(usize, &'n Node)> {
    for _ in 0..MAX_DEPTH {
        match &node.kind {
            Kind::Struct(entries) => {
                return entries.iter().find(|e| e.name == name).map(|e| (e.name_start, &e.value));
            }
            Kind::Tuple(items) if items.len() == 1 => node = &items[0],
            _ => return None,
        }
    }
    None
}

/// Looks for an element, looking through a one-element wrapper around a tuple or list (`LookAt((x, y, z))`).
fn find_index(mut node: &Node, index: usize) -> Option<(usize, &Node)> {
    if let Kind::Tuple(items) = &node.kind
        && let [inner @ Node { kind: Kind::Tuple(_) | Kind::List(_), .. }] = items.as_slice()
    {
        node = inner;
    }
    match &node.kind {
        Kind::Tuple(items) | Kind::List(items) => items.get(index).map(|n| (n.start, n)),
        _ => None,
    }
}

/// The byte offset of a 1-based line and character column in `src`, clamped to the text.
pub(crate) fn offset_of(src: &str, line: usize, column: usize) -> usize {
    let mut offset = 0;
    for _ in 1..line {
        match src[offset..].find('\n') {
            Some(i) => offset += i + 1,
            None => return src.len(),
        }
    }
    let rest = &src[offset..];
    let line_end = rest.find('\n').unwrap_or(rest.len());
    offset + rest[..line_end].char_indices().nth(column.saturating_sub(1)).map_or(line_end, |(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Position;

    const SRC: &str = r##"#![enable(implicit_some)]
// A comment with ( and "quotes"
(
    version: 1,
    lights: [
        (name: "a(b", kind: Spot(inner_angle_degrees: 10.0, outer_angle_degrees: 20.0)),
        (
            name: r#"raw "str" )"#, /* nested /* comment */ ) */
            kind: Point,
            aim: LookAt((0.0, -1.5e-3, 2.0)),
        ),
    ],
    medium: (phase: Nishita(k: 'x')),
)"##;

    fn pos(src: &str, path: &FieldPath) -> Position {
        Position::from_offset(src, Tree::parse(src).locate(path).unwrap())
    }

    #[test]
    fn locates_nested_fields_through_strings_and_comments() {
        let root = FieldPath::root();
        let outer = root.f("lights").i(0).f("kind").f("outer_angle_degrees");
        assert_eq!(pos(SRC, &outer), Position { line: 6, column: 61 });
        assert_eq!(pos(SRC, &root.f("lights").i(1).f("kind")), Position { line: 9, column: 13 });
        assert_eq!(pos(SRC, &root.f("medium").f("phase").f("k")), Position { line: 13, column: 29 });
        // Through a newtype variant: the third component of the look-at target.
        assert_eq!(pos(SRC, &root.f("lights").i(1).f("aim").i(2)), Position { line: 10, column: 40 });
        // A field left out: the deepest part present.
        assert_eq!(pos(SRC, &root.f("lights").i(1).f("intensity_candela")), Position { line: 7, column: 9 });
        assert_eq!(pos(SRC, &root.f("render")), Position { line: 3, column: 1 });
    }

    #[test]
    fn names_the_field_at_a_position() {
        let tree = Tree::parse(SRC);
        let at = |line, column| tree.path_at(offset_of(SRC, line, column)).to_string();
        assert_eq!(at(6, 82), "lights[0].kind.outer_angle_degrees");
        assert_eq!(at(10, 32), "lights[1].aim[1]");
        assert_eq!(at(10, 30), "lights[1].aim");
        assert_eq!(at(4, 5), "version");
        assert_eq!(at(2, 5), "");
    }

    #[test]
    fn tolerates_truncated_input() {
        let cut = &SRC[..SRC.find("outer_angle").unwrap() + 25];
        let tree = Tree::parse(cut);
        assert_eq!(tree.path_at(cut.len()).to_string(), "lights[0].kind.outer_angle_degrees");
        for end in 0..SRC.len() {
            if SRC.is_char_boundary(end) {
                let t = Tree::parse(&SRC[..end]);
                let _ = t.path_at(end);
                let _ = t.locate(&FieldPath::root().f("lights").i(1).f("aim"));
            }
        }
    }

    #[test]
    fn deep_nesting_does_not_overflow() {
        let deep = "(".repeat(100_000) + &")".repeat(100_000);
        let tree = Tree::parse(&deep);
        let _ = tree.path_at(50_000);
        let deep = "[".repeat(100_000);
        let _ = Tree::parse(&deep).path_at(10);
    }

    #[test]
    fn offsets_round_trip_positions() {
        let src = "ab\nçd\n\nx";
        for (offset, _) in src.char_indices() {
            let p = Position::from_offset(src, offset);
            assert_eq!(offset_of(src, p.line, p.column), offset);
        }
    }
}
