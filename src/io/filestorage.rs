//! A reader for the YAML and JSON that OpenCV's `cv::FileStorage` writes, and for ROS
//! `camera_info` YAML: the `%YAML:1.0` directive and `---` (which generic YAML 1.2 parsers
//! reject), block mappings and sequences by indentation, flow sequences and mappings that may span
//! lines, plain and quoted scalars, comments, and tags such as `!!opencv-matrix`. JSON documents
//! are read with `serde_json`. Used for camera files and DetectorParameters files; it parses text
//! and never touches the file system.

use std::fmt;

use crate::Error;

/// A document tree node, shared by the YAML and JSON readers.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// A scalar as written (quotes removed), with whether it was quoted.
    Scalar {
        /// The text.
        text: String,
        /// Whether it was quoted (a quoted scalar is a string, never a number).
        quoted: bool,
    },
    /// A sequence.
    Seq(Vec<Node>),
    /// Keys in file order, with an optional tag (`!!opencv-matrix`).
    Map {
        /// The entries in file order.
        entries: Vec<(String, Node)>,
        /// The tag, if any.
        tag: Option<String>,
    },
    /// An empty value (`key:` with nothing after it, JSON `null`).
    Null,
}

impl Node {
    /// The entries if this is a mapping.
    pub fn as_map(&self) -> Option<&[(String, Node)]> {
        match self {
            Node::Map { entries, .. } => Some(entries),
            _ => None,
        }
    }

    /// The value of `key` in a mapping.
    pub fn get(&self, key: &str) -> Option<&Node> {
        match self {
            Node::Map { entries, .. } => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// What the node is, for error messages ("a scalar", ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Node::Scalar { .. } => "a scalar",
            Node::Seq(_) => "a sequence",
            Node::Map { .. } => "a mapping",
            Node::Null => "empty",
        }
    }
}

/// Where an error is: the file's display name and the field.
pub struct Ctx<'a> {
    /// The display name (path) of the file.
    pub file: &'a str,
}

impl Ctx<'_> {
    /// An error naming the file and, if not empty, the field.
    pub fn err(&self, field: &str, msg: impl fmt::Display) -> Error {
        if field.is_empty() {
            Error::Format(format!("{}: {msg}", self.file))
        } else {
            Error::Format(format!("{}: field `{field}`: {msg}", self.file))
        }
    }
}

/// A YAML / OpenCV number: `1000.`, `-2.5e-3`, `.Inf`, `-.inf`, `.NaN`, integers.
pub fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    match t.to_ascii_lowercase().as_str() {
        ".inf" | "+.inf" => return Some(f64::INFINITY),
        "-.inf" => return Some(f64::NEG_INFINITY),
        ".nan" => return Some(f64::NAN),
        _ => {}
    }
    // Rust's parser also accepts "inf", "nan", "infinity": not numbers in YAML or JSON.
    if !t
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
    {
        return None;
    }
    t.parse::<f64>().ok()
}

/// A numeric scalar.
pub fn number(ctx: &Ctx, field: &str, node: &Node) -> Result<f64, Error> {
    match node {
        Node::Scalar {
            text,
            quoted: false,
        } => parse_number(text).ok_or_else(|| ctx.err(field, format!("`{text}` is not a number"))),
        Node::Scalar { text, quoted: true } => {
            Err(ctx.err(field, format!("\"{text}\" is a string, not a number")))
        }
        other => Err(ctx.err(field, format!("expected a number, found {}", other.kind()))),
    }
}

/// A non-negative integer scalar.
pub fn integer(ctx: &Ctx, field: &str, node: &Node) -> Result<u32, Error> {
    let v = number(ctx, field, node)?;
    if v.fract() != 0.0 || !(0.0..=f64::from(u32::MAX)).contains(&v) {
        return Err(ctx.err(field, format!("{v} is not a non-negative integer")));
    }
    Ok(v as u32)
}

/// A matrix field: an `opencv-matrix` / ROS `{rows, cols, data}` mapping, or a flat list (the
/// ROS message form). Returns (rows, cols, values).
pub fn matrix(ctx: &Ctx, field: &str, node: &Node) -> Result<(usize, usize, Vec<f64>), Error> {
    let values = |data: &Node, what: &str| -> Result<Vec<f64>, Error> {
        match data {
            Node::Seq(items) => items
                .iter()
                .enumerate()
                .map(|(i, v)| number(ctx, &format!("{field}.{what}[{i}]"), v))
                .collect(),
            Node::Null => Ok(Vec::new()),
            other => Err(ctx.err(
                &format!("{field}.{what}"),
                format!("expected a sequence of numbers, found {}", other.kind()),
            )),
        }
    };
    match node {
        Node::Seq(_) => {
            let v = values(node, "")?;
            Ok((1, v.len(), v))
        }
        Node::Map { tag, .. } => {
            if let Some(t) = tag {
                let t = t.trim_start_matches('!');
                if t != "opencv-matrix" {
                    return Err(ctx.err(field, format!("unsupported type `{t}`")));
                }
            }
            if let Some(Node::Scalar { text, .. }) = node.get("type_id")
                && text != "opencv-matrix"
            {
                return Err(ctx.err(field, format!("unsupported type_id `{text}`")));
            }
            let get = |k: &str| {
                node.get(k)
                    .ok_or_else(|| ctx.err(field, format!("missing `{k}`")))
            };
            let rows = integer(ctx, &format!("{field}.rows"), get("rows")?)? as usize;
            let cols = integer(ctx, &format!("{field}.cols"), get("cols")?)? as usize;
            let mut single = false;
            if let Some(dt) = node.get("dt") {
                match dt {
                    Node::Scalar { text, .. }
                        if matches!(text.as_str(), "d" | "f" | "i" | "u" | "s" | "w" | "c") =>
                    {
                        single = text == "f";
                    }
                    Node::Scalar { text, .. } => {
                        return Err(ctx.err(
                            &format!("{field}.dt"),
                            format!("`{text}` is not a single-channel element type"),
                        ));
                    }
                    other => {
                        return Err(
                            ctx.err(&format!("{field}.dt"), format!("found {}", other.kind()))
                        );
                    }
                }
            }
            let mut v = values(get("data")?, "data")?;
            if single {
                // A `float` matrix: OpenCV reads the decimal into a float (then converts it to
                // double where it uses it); the file has only float precision.
                for x in &mut v {
                    *x = f64::from(*x as f32);
                }
            }
            if v.len() != rows * cols {
                return Err(ctx.err(
                    &format!("{field}.data"),
                    format!(
                        "{} values but rows × cols = {rows} × {cols} = {}",
                        v.len(),
                        rows * cols
                    ),
                ));
            }
            Ok((rows, cols, v))
        }
        other => Err(ctx.err(field, format!("expected a matrix, found {}", other.kind()))),
    }
}

fn from_json(v: &serde_json::Value) -> Node {
    use serde_json::Value;
    match v {
        Value::Null => Node::Null,
        Value::Bool(b) => Node::Scalar {
            text: b.to_string(),
            quoted: false,
        },
        Value::Number(n) => Node::Scalar {
            text: n.to_string(),
            quoted: false,
        },
        Value::String(s) => Node::Scalar {
            text: s.clone(),
            quoted: true,
        },
        Value::Array(a) => Node::Seq(a.iter().map(from_json).collect()),
        Value::Object(o) => Node::Map {
            entries: o.iter().map(|(k, v)| (k.clone(), from_json(v))).collect(),
            tag: None,
        },
    }
}

/// The subset of YAML that camera files use: block mappings and sequences by indentation, flow
/// sequences / mappings (which may span lines), plain and quoted scalars, comments, tags, and
/// OpenCV's `%YAML:1.0` directive.
mod yaml {
    use super::Node;

    type PResult<T> = Result<T, (usize, String)>;

    struct Line<'a> {
        no: usize,
        indent: usize,
        text: &'a str,
    }

    /// Strips a comment (`#` at the start or after whitespace, outside quotes).
    fn strip_comment(s: &str) -> &str {
        let b = s.as_bytes();
        let (mut sq, mut dq) = (false, false);
        for i in 0..b.len() {
            match b[i] {
                b'\'' if !dq => sq = !sq,
                b'"' if !sq && (i == 0 || b[i - 1] != b'\\') => dq = !dq,
                b'#' if !sq && !dq && (i == 0 || b[i - 1] == b' ' || b[i - 1] == b'\t') => {
                    return &s[..i];
                }
                _ => {}
            }
        }
        s
    }

    pub(super) fn parse(text: &str) -> PResult<Node> {
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let raw = raw.trim_start_matches('\u{feff}');
            let body = strip_comment(raw).trim_end();
            let trimmed = body.trim_start();
            if trimmed.is_empty() {
                continue;
            }
            if raw.starts_with('%') || trimmed == "---" || trimmed == "..." {
                continue;
            }
            if body.starts_with('\t') {
                return Err((i + 1, "tab used for indentation".into()));
            }
            let indent = body.len() - trimmed.len();
            let text = trimmed.strip_prefix("--- ").unwrap_or(trimmed);
            lines.push(Line {
                no: i + 1,
                indent,
                text,
            });
        }
        if lines.is_empty() {
            return Err((1, "the file is empty".into()));
        }
        let mut p = Parser {
            lines,
            idx: 0,
            depth: 0,
        };
        let indent = p.lines[0].indent;
        let root = p.block(indent)?;
        if p.idx < p.lines.len() {
            let l = &p.lines[p.idx];
            return Err((l.no, format!("unexpected `{}` (bad indentation?)", l.text)));
        }
        Ok(root)
    }

    struct Parser<'a> {
        lines: Vec<Line<'a>>,
        idx: usize,
        depth: usize,
    }

    fn is_seq_item(t: &str) -> bool {
        t == "-" || t.starts_with("- ")
    }

    /// Splits `key: value` at the first `:` followed by a space or the end, outside quotes and
    /// flow brackets. Returns None for a line that is not a mapping entry.
    fn split_key(t: &str) -> Option<(String, &str)> {
        let b = t.as_bytes();
        if b.first().is_some_and(|c| matches!(c, b'[' | b'{')) {
            return None;
        }
        if let Some(q @ (b'"' | b'\'')) = b.first().copied() {
            let end = t[1..].find(q as char)? + 1;
            let rest = t[end + 1..].trim_start();
            let rest = rest.strip_prefix(':')?;
            return Some((t[1..end].to_string(), rest.trim_start()));
        }
        for i in 0..b.len() {
            if b[i] == b':' && (i + 1 == b.len() || b[i + 1] == b' ') {
                return Some((t[..i].trim_end().to_string(), t[i + 1..].trim_start()));
            }
        }
        None
    }

    impl<'a> Parser<'a> {
        fn block(&mut self, indent: usize) -> PResult<Node> {
            self.depth += 1;
            if self.depth > MAX_DEPTH {
                return Err((self.lines[self.idx].no, "nested too deeply".into()));
            }
            let r = self.block_inner(indent);
            self.depth -= 1;
            r
        }

        fn block_inner(&mut self, indent: usize) -> PResult<Node> {
            let l = &self.lines[self.idx];
            if is_seq_item(l.text) {
                self.sequence(indent)
            } else {
                self.mapping(indent)
            }
        }

        fn mapping(&mut self, indent: usize) -> PResult<Node> {
            let mut entries: Vec<(String, Node)> = Vec::new();
            while self.idx < self.lines.len() {
                let (no, ind, text) = {
                    let l = &self.lines[self.idx];
                    (l.no, l.indent, l.text)
                };
                if ind < indent {
                    break;
                }
                if ind > indent {
                    return Err((no, format!("unexpected indentation at `{text}`")));
                }
                if is_seq_item(text) {
                    break;
                }
                let (key, rest) = split_key(text)
                    .ok_or((no, format!("expected `key: value`, found `{text}`")))?;
                if entries.iter().any(|(k, _)| *k == key) {
                    return Err((no, format!("duplicate key `{key}`")));
                }
                self.idx += 1;
                let value = self.value(no, indent, rest, true)?;
                entries.push((key, value));
            }
            Ok(Node::Map { entries, tag: None })
        }

        fn sequence(&mut self, indent: usize) -> PResult<Node> {
            let mut items = Vec::new();
            while self.idx < self.lines.len() {
                let (no, ind, text) = {
                    let l = &self.lines[self.idx];
                    (l.no, l.indent, l.text)
                };
                if ind != indent || !is_seq_item(text) {
                    if ind > indent {
                        return Err((no, format!("unexpected indentation at `{text}`")));
                    }
                    break;
                }
                let rest = text[1..].trim_start();
                if !rest.is_empty() && split_key(rest).is_some() {
                    // `- key: value`: a mapping whose first entry is on this line.
                    let offset = text.len() - rest.len();
                    self.lines[self.idx].indent = indent + offset;
                    self.lines[self.idx].text = rest;
                    items.push(self.mapping(indent + offset)?);
                } else {
                    self.idx += 1;
                    items.push(self.value(no, indent, rest, false)?);
                }
            }
            Ok(Node::Seq(items))
        }

        /// The value after `key:` (or `-`) on line `no` of a node at `indent`.
        fn value(
            &mut self,
            no: usize,
            indent: usize,
            rest: &'a str,
            in_map: bool,
        ) -> PResult<Node> {
            let mut rest = rest;
            let mut tag = None;
            if rest.starts_with('!') {
                let end = rest.find(' ').unwrap_or(rest.len());
                tag = Some(rest[..end].trim_start_matches('!').to_string());
                rest = rest[end..].trim_start();
            }
            let node = if rest.is_empty() {
                match self.lines.get(self.idx) {
                    Some(next) if next.indent > indent => {
                        let ni = next.indent;
                        self.block(ni)?
                    }
                    // A sequence may sit at the same indentation as its key.
                    Some(next) if in_map && next.indent == indent && is_seq_item(next.text) => {
                        self.sequence(indent)?
                    }
                    _ => Node::Null,
                }
            } else if rest.starts_with('[') || rest.starts_with('{') {
                // Gather continuation lines until the brackets balance.
                let mut buf = rest.to_string();
                while !balanced(&buf)? {
                    let Some(next) = self.lines.get(self.idx) else {
                        return Err((no, "unterminated `[` or `{`".into()));
                    };
                    buf.push(' ');
                    buf.push_str(next.text);
                    self.idx += 1;
                }
                let mut f = Flow {
                    s: buf.as_bytes(),
                    i: 0,
                    line: no,
                    depth: 0,
                };
                let v = f.value()?;
                f.ws();
                if f.i != f.s.len() {
                    return Err((no, format!("unexpected text after `{}`", &buf[..f.i])));
                }
                v
            } else {
                scalar(rest).map_err(|m| (no, m))?
            };
            Ok(match (tag, node) {
                (Some(t), Node::Map { entries, .. }) => Node::Map {
                    entries,
                    tag: Some(t),
                },
                (_, n) => n,
            })
        }
    }

    fn balanced(s: &str) -> PResult<bool> {
        let mut depth = 0i32;
        let (mut sq, mut dq) = (false, false);
        let b = s.as_bytes();
        for i in 0..b.len() {
            match b[i] {
                b'\'' if !dq => sq = !sq,
                b'"' if !sq && (i == 0 || b[i - 1] != b'\\') => dq = !dq,
                b'[' | b'{' if !sq && !dq => depth += 1,
                b']' | b'}' if !sq && !dq => depth -= 1,
                _ => {}
            }
        }
        Ok(depth <= 0)
    }

    fn scalar(s: &str) -> Result<Node, String> {
        let s = s.trim();
        if let Some(inner) = s.strip_prefix('"') {
            let inner = inner
                .strip_suffix('"')
                .ok_or(format!("unterminated string `{s}`"))?;
            return Ok(Node::Scalar {
                text: unescape(inner),
                quoted: true,
            });
        }
        if let Some(inner) = s.strip_prefix('\'') {
            let inner = inner
                .strip_suffix('\'')
                .ok_or(format!("unterminated string `{s}`"))?;
            return Ok(Node::Scalar {
                text: inner.replace("''", "'"),
                quoted: true,
            });
        }
        if s == "~" || s == "null" {
            return Ok(Node::Null);
        }
        Ok(Node::Scalar {
            text: s.to_string(),
            quoted: false,
        })
    }

    fn unescape(s: &str) -> String {
        let mut out = String::with_capacity(s.len());
        let mut it = s.chars();
        while let Some(c) = it.next() {
            if c == '\\' {
                match it.next() {
                    Some('n') => out.push('\n'),
                    Some('t') => out.push('\t'),
                    Some(o) => out.push(o),
                    None => {}
                }
            } else {
                out.push(c);
            }
        }
        out
    }

    /// Nesting deeper than this is rejected (camera files nest 2 levels; this bounds the
    /// recursion on hostile input).
    const MAX_DEPTH: usize = 64;

    struct Flow<'b> {
        s: &'b [u8],
        i: usize,
        line: usize,
        depth: usize,
    }

    impl Flow<'_> {
        fn ws(&mut self) {
            while self.i < self.s.len() && (self.s[self.i] as char).is_ascii_whitespace() {
                self.i += 1;
            }
        }

        fn err<T>(&self, msg: impl Into<String>) -> PResult<T> {
            Err((self.line, msg.into()))
        }

        fn value(&mut self) -> PResult<Node> {
            self.depth += 1;
            if self.depth > MAX_DEPTH {
                return self.err("nested too deeply");
            }
            let v = self.value_inner();
            self.depth -= 1;
            v
        }

        fn value_inner(&mut self) -> PResult<Node> {
            self.ws();
            match self.s.get(self.i) {
                Some(b'[') => {
                    self.i += 1;
                    let mut items = Vec::new();
                    loop {
                        self.ws();
                        if self.s.get(self.i) == Some(&b']') {
                            self.i += 1;
                            return Ok(Node::Seq(items));
                        }
                        items.push(self.value()?);
                        self.ws();
                        match self.s.get(self.i) {
                            Some(b',') => self.i += 1,
                            Some(b']') => {}
                            _ => return self.err("expected `,` or `]` in a flow sequence"),
                        }
                    }
                }
                Some(b'{') => {
                    self.i += 1;
                    let mut entries = Vec::new();
                    loop {
                        self.ws();
                        if self.s.get(self.i) == Some(&b'}') {
                            self.i += 1;
                            return Ok(Node::Map { entries, tag: None });
                        }
                        let key = match self.value()? {
                            Node::Scalar { text, .. } => text,
                            _ => return self.err("a flow mapping key must be a scalar"),
                        };
                        self.ws();
                        if self.s.get(self.i) != Some(&b':') {
                            return self.err(format!("expected `:` after `{key}`"));
                        }
                        self.i += 1;
                        let v = self.value()?;
                        entries.push((key, v));
                        self.ws();
                        match self.s.get(self.i) {
                            Some(b',') => self.i += 1,
                            Some(b'}') => {}
                            _ => return self.err("expected `,` or `}` in a flow mapping"),
                        }
                    }
                }
                Some(q @ (b'"' | b'\'')) => {
                    let q = *q;
                    let start = self.i;
                    self.i += 1;
                    while self.i < self.s.len()
                        && !(self.s[self.i] == q && self.s[self.i - 1] != b'\\')
                    {
                        self.i += 1;
                    }
                    if self.i >= self.s.len() {
                        return self.err("unterminated string");
                    }
                    self.i += 1;
                    let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                    scalar(&text).map_err(|m| (self.line, m))
                }
                Some(_) => {
                    let start = self.i;
                    while self.i < self.s.len() {
                        let c = self.s[self.i];
                        if matches!(c, b',' | b']' | b'}')
                            || (c == b':'
                                && self
                                    .s
                                    .get(self.i + 1)
                                    .is_none_or(|n| n.is_ascii_whitespace()))
                        {
                            break;
                        }
                        self.i += 1;
                    }
                    let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                    if text.trim().is_empty() {
                        return self.err("empty value in a flow collection");
                    }
                    scalar(&text).map_err(|m| (self.line, m))
                }
                None => self.err("unexpected end of a flow collection"),
            }
        }
    }
}

/// Parses a FileStorage document: JSON when the text starts with `{`, otherwise YAML. XML
/// FileStorage files are recognised and rejected with a message. `name` starts every error.
pub fn parse(text: &str, name: &str) -> Result<Node, Error> {
    let ctx = Ctx { file: name };
    let t = text.trim_start_matches('\u{feff}').trim_start();
    if t.starts_with('{') {
        let value: serde_json::Value =
            serde_json::from_str(t).map_err(|e| ctx.err("", format!("invalid JSON: {e}")))?;
        Ok(from_json(&value))
    } else if t.starts_with("<?xml") || t.starts_with("<opencv_storage") {
        Err(ctx.err(
            "",
            "XML FileStorage files are not supported; write YAML or JSON (e.g. cv2.FileStorage(\"file.yml\", cv2.FILE_STORAGE_WRITE))",
        ))
    } else {
        yaml::parse(text).map_err(|(line, msg)| ctx.err("", format!("line {line}: {msg}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OPENCV_YAML: &str = "%YAML:1.0\n---\nimage_width: 640\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.0e+02, 0., 3.195e+02, 0.,\n       5.0e+02, 2.395e+02, 0., 0., 1. ]\nname: \"cam # 1\"\n";

    #[test]
    fn reads_opencv_yaml_and_json() {
        let n = parse(OPENCV_YAML, "cam.yml").unwrap();
        let ctx = Ctx { file: "cam.yml" };
        assert_eq!(
            integer(&ctx, "image_width", n.get("image_width").unwrap()).unwrap(),
            640
        );
        let (r, c, d) = matrix(&ctx, "camera_matrix", n.get("camera_matrix").unwrap()).unwrap();
        assert_eq!((r, c, d[2]), (3, 3, 319.5));
        assert!(
            matches!(n.get("name"), Some(Node::Scalar { text, quoted: true }) if text == "cam # 1")
        );
        let j = parse(r#"{ "m": { "type_id": "opencv-matrix", "rows": 1, "cols": 2, "dt": "d", "data": [ 1.5, 2.0 ] } }"#, "c.json").unwrap();
        let (_, _, d) = matrix(&Ctx { file: "c.json" }, "m", j.get("m").unwrap()).unwrap();
        assert_eq!(d, vec![1.5, 2.0]);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let n = parse(
            "m: !!opencv-matrix\n  rows: 2\n  cols: 2\n  dt: d\n  data: [1, 2, x, 4]\n",
            "bad.yml",
        )
        .unwrap();
        let e = matrix(&Ctx { file: "bad.yml" }, "m", n.get("m").unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.yml") && e.contains("`m.data[2]`") && e.contains("`x`"),
            "{e}"
        );
        assert!(
            parse("{ \"a\": [1, 2 }", "j.json")
                .unwrap_err()
                .to_string()
                .contains("j.json")
        );
        assert!(
            parse("<?xml version=\"1.0\"?>", "x.xml")
                .unwrap_err()
                .to_string()
                .contains("XML")
        );
    }
}
