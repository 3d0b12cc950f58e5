//! A reader for the YAML and JSON that OpenCV's `cv::FileStorage` writes (and for the similar
//! YAML of ROS `camera_info` files): the `%YAML:1.0` header, `---`, block mappings by
//! indentation, block sequences (`- item`), flow sequences and mappings (`[ ... ]`, `{ ... }`,
//! which may span lines), plain and quoted scalars, `#` comments, and tags such as
//! `!!opencv-matrix`, which generic YAML parsers reject. A JSON document is read as one flow
//! mapping. Only the structure is parsed here; callers interpret scalars.

use crate::Error;

/// A parsed value.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// A scalar, unquoted (numbers stay text so callers can report bad ones verbatim).
    Scalar(String),
    /// A sequence.
    Seq(Vec<Node>),
    /// A mapping, in file order.
    Map(Vec<(String, Node)>),
}

impl Node {
    /// The entries if this is a mapping.
    pub fn as_map(&self) -> Option<&[(String, Node)]> {
        match self {
            Node::Map(m) => Some(m),
            _ => None,
        }
    }

    /// The value of `key` if this is a mapping that has it.
    pub fn get(&self, key: &str) -> Option<&Node> {
        self.as_map()?
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v)
    }

    /// The text if this is a scalar.
    pub fn as_scalar(&self) -> Option<&str> {
        match self {
            Node::Scalar(s) => Some(s),
            _ => None,
        }
    }
}

/// Parses a FileStorage YAML or JSON document; `source` names it in error messages.
pub fn parse(text: &str, source: &str) -> Result<Node, Error> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') {
        let mut p = Flow {
            chars: trimmed.char_indices().collect(),
            pos: 0,
            text: trimmed,
            source,
        };
        let node = p.value()?;
        p.skip_ws();
        if p.pos != p.chars.len() {
            return Err(p.error("unexpected text after the JSON document"));
        }
        return Ok(node);
    }
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = strip_comment(raw);
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('%') || trimmed == "---" || trimmed == "..." {
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        lines.push(Line {
            no: i + 1,
            indent,
            text: line.trim_end().to_string(),
        });
    }
    let mut b = Block {
        lines,
        pos: 0,
        source,
    };
    if b.lines.is_empty() {
        return Ok(Node::Map(Vec::new()));
    }
    let indent = b.lines[0].indent;
    let node = b.node(indent)?;
    if b.pos < b.lines.len() {
        let l = &b.lines[b.pos];
        return Err(Error::Format(format!(
            "{source}: line {}: unexpected indentation",
            l.no
        )));
    }
    Ok(node)
}

/// Removes a `#` comment that is not inside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') if i == 0 || line[..i].ends_with([' ', '\t']) => return &line[..i],
            _ => {}
        }
    }
    line
}

struct Line {
    no: usize,
    indent: usize,
    text: String,
}

struct Block<'a> {
    lines: Vec<Line>,
    pos: usize,
    source: &'a str,
}

impl Block<'_> {
    fn err(&self, no: usize, what: &str) -> Error {
        Error::Format(format!("{}: line {no}: {what}", self.source))
    }

    /// A block node whose lines start at `indent`.
    fn node(&mut self, indent: usize) -> Result<Node, Error> {
        let first = &self.lines[self.pos];
        if first.text.trim_start().starts_with("- ") || first.text.trim() == "-" {
            self.sequence(indent)
        } else {
            self.mapping(indent)
        }
    }

    fn mapping(&mut self, indent: usize) -> Result<Node, Error> {
        let mut entries = Vec::new();
        while self.pos < self.lines.len() {
            let (no, ind) = (self.lines[self.pos].no, self.lines[self.pos].indent);
            if ind < indent {
                break;
            }
            if ind > indent {
                return Err(self.err(no, "unexpected indentation"));
            }
            let text = self.lines[self.pos].text.trim().to_string();
            let (key, rest) =
                split_key(&text).ok_or_else(|| self.err(no, "expected `key: value`"))?;
            self.pos += 1;
            let value = self.value_after_key(rest, indent, no)?;
            entries.push((key, value));
        }
        Ok(Node::Map(entries))
    }

    fn sequence(&mut self, indent: usize) -> Result<Node, Error> {
        let mut items = Vec::new();
        while self.pos < self.lines.len() {
            let (no, ind) = (self.lines[self.pos].no, self.lines[self.pos].indent);
            if ind < indent {
                break;
            }
            let text = self.lines[self.pos].text.trim().to_string();
            if ind > indent || !(text.starts_with("- ") || text == "-") {
                return Err(self.err(no, "expected a sequence item `- value`"));
            }
            let rest = text[1..].trim().to_string();
            self.pos += 1;
            if rest.is_empty() {
                items.push(self.nested(indent, no)?);
            } else if let Some((key, after)) = split_key(&rest) {
                // `- key: value` starts a mapping item; its other keys are indented further.
                let item_indent = ind + (text.len() - rest.len());
                let first = self.value_after_key(after, item_indent, no)?;
                let mut entries = vec![(key, first)];
                if self.pos < self.lines.len() && self.lines[self.pos].indent == item_indent {
                    if let Node::Map(more) = self.mapping(item_indent)? {
                        entries.extend(more);
                    }
                }
                items.push(Node::Map(entries));
            } else {
                items.push(self.inline(&rest, no)?);
            }
        }
        Ok(Node::Seq(items))
    }

    /// The value after `key:` on line `no`: inline, or a nested block (possibly after a tag).
    fn value_after_key(&mut self, rest: &str, indent: usize, no: usize) -> Result<Node, Error> {
        let rest = strip_tag(rest.trim());
        if rest.is_empty() {
            self.nested(indent, no)
        } else {
            self.inline(rest, no)
        }
    }

    /// A block nested under a line of indentation `indent` (empty if none follows).
    fn nested(&mut self, indent: usize, no: usize) -> Result<Node, Error> {
        match self.lines.get(self.pos) {
            Some(l) if l.indent > indent => {
                let ind = l.indent;
                self.node(ind)
            }
            // A sequence may sit at the same indentation as its key (`key:\n- a\n- b`).
            Some(l) if l.indent == indent && l.text.trim_start().starts_with("- ") => {
                self.sequence(indent)
            }
            _ => {
                let _ = no;
                Ok(Node::Scalar(String::new()))
            }
        }
    }

    /// An inline value; flow collections may continue on the following lines.
    fn inline(&mut self, rest: &str, no: usize) -> Result<Node, Error> {
        if rest.starts_with('[') || rest.starts_with('{') {
            let mut text = rest.to_string();
            loop {
                let mut p = Flow {
                    chars: text.char_indices().collect(),
                    pos: 0,
                    text: &text,
                    source: self.source,
                };
                match p.value() {
                    Ok(node) => {
                        p.skip_ws();
                        if p.pos != p.chars.len() {
                            return Err(self.err(no, "unexpected text after a flow collection"));
                        }
                        return Ok(node);
                    }
                    Err(_) if p.at_end() && self.pos < self.lines.len() => {
                        text.push(' ');
                        text.push_str(self.lines[self.pos].text.trim());
                        self.pos += 1;
                    }
                    Err(e) => return Err(self.err(no, &strip_source(&e, self.source))),
                }
            }
        }
        Ok(Node::Scalar(unquote(rest)))
    }
}

fn strip_source(e: &Error, source: &str) -> String {
    let m = match e {
        Error::InvalidArgument(m) | Error::Decode(m) | Error::Format(m) => m.as_str(),
    };
    m.strip_prefix(source)
        .and_then(|m| m.strip_prefix(": "))
        .unwrap_or(m)
        .to_string()
}

/// Splits `key: value` (or `key:`); keys may be quoted.
fn split_key(text: &str) -> Option<(String, &str)> {
    if let Some(q) = text.chars().next().filter(|c| *c == '"' || *c == '\'') {
        let end = text[1..].find(q)? + 1;
        let after = text[end + 1..].trim_start().strip_prefix(':')?;
        return Some((text[1..end].to_string(), after));
    }
    let idx = text
        .find(": ")
        .or_else(|| text.strip_suffix(':').map(|s| s.len()))?;
    let key = text[..idx].trim();
    if key.is_empty() || key.contains(['[', '{', '"']) {
        return None;
    }
    Some((key.to_string(), &text[(idx + 1).min(text.len())..]))
}

fn strip_tag(v: &str) -> &str {
    if v.starts_with('!') {
        v.find(' ').map(|i| v[i..].trim_start()).unwrap_or("")
    } else {
        v
    }
}

fn unquote(v: &str) -> String {
    let v = v.trim();
    if v.len() >= 2
        && ((v.starts_with('"') && v.ends_with('"')) || (v.starts_with('\'') && v.ends_with('\'')))
    {
        v[1..v.len() - 1].to_string()
    } else {
        v.to_string()
    }
}

/// Flow (JSON-like) collections.
struct Flow<'a> {
    chars: Vec<(usize, char)>,
    pos: usize,
    text: &'a str,
    source: &'a str,
}

impl Flow<'_> {
    fn error(&self, what: &str) -> Error {
        let line = self
            .chars
            .get(self.pos)
            .map(|(i, _)| self.text[..*i].lines().count())
            .unwrap_or(0);
        Error::Format(format!(
            "{}: {what} (near line {})",
            self.source,
            line.max(1)
        ))
    }

    fn at_end(&self) -> bool {
        self.pos >= self.chars.len()
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).map(|c| c.1)
    }

    fn skip_ws(&mut self) {
        while let Some(c) = self.peek() {
            if c.is_whitespace() {
                self.pos += 1;
            } else {
                break;
            }
        }
    }

    fn value(&mut self) -> Result<Node, Error> {
        self.skip_ws();
        match self.peek() {
            None => Err(self.error("unexpected end of input")),
            Some('[') => {
                self.pos += 1;
                let mut items = Vec::new();
                loop {
                    self.skip_ws();
                    if self.peek() == Some(']') {
                        self.pos += 1;
                        return Ok(Node::Seq(items));
                    }
                    items.push(self.value()?);
                    self.skip_ws();
                    match self.peek() {
                        Some(',') => self.pos += 1,
                        Some(']') => {}
                        None => return Err(self.error("unterminated `[`")),
                        Some(c) => {
                            return Err(self.error(&format!("expected `,` or `]`, found `{c}`")));
                        }
                    }
                }
            }
            Some('{') => {
                self.pos += 1;
                let mut entries = Vec::new();
                loop {
                    self.skip_ws();
                    if self.peek() == Some('}') {
                        self.pos += 1;
                        return Ok(Node::Map(entries));
                    }
                    let key = match self.value()? {
                        Node::Scalar(s) => s,
                        _ => return Err(self.error("a mapping key must be a scalar")),
                    };
                    self.skip_ws();
                    if self.peek() != Some(':') {
                        return Err(self.error(&format!("expected `:` after key `{key}`")));
                    }
                    self.pos += 1;
                    let v = self.value()?;
                    entries.push((key, v));
                    self.skip_ws();
                    match self.peek() {
                        Some(',') => self.pos += 1,
                        Some('}') => {}
                        None => return Err(self.error("unterminated `{`")),
                        Some(c) => {
                            return Err(self.error(&format!("expected `,` or `}}`, found `{c}`")));
                        }
                    }
                }
            }
            Some(q @ ('"' | '\'')) => {
                self.pos += 1;
                let mut s = String::new();
                loop {
                    match self.peek() {
                        None => return Err(self.error("unterminated string")),
                        Some(c) if c == q => {
                            self.pos += 1;
                            return Ok(Node::Scalar(s));
                        }
                        Some('\\') if q == '"' => {
                            self.pos += 1;
                            let c = self
                                .peek()
                                .ok_or_else(|| self.error("unterminated string"))?;
                            s.push(match c {
                                'n' => '\n',
                                't' => '\t',
                                other => other,
                            });
                            self.pos += 1;
                        }
                        Some(c) => {
                            s.push(c);
                            self.pos += 1;
                        }
                    }
                }
            }
            Some('!') => {
                // a tag before a flow value (`!!opencv-matrix { ... }`)
                while let Some(c) = self.peek() {
                    if c.is_whitespace() {
                        break;
                    }
                    self.pos += 1;
                }
                self.value()
            }
            Some(_) => {
                let start = self.pos;
                while let Some(c) = self.peek() {
                    if matches!(c, ',' | ']' | '}' | ':') && !(c == ':' && self.next_is_not_space())
                    {
                        break;
                    }
                    self.pos += 1;
                }
                let s: String = self.chars[start..self.pos].iter().map(|c| c.1).collect();
                Ok(Node::Scalar(s.trim().to_string()))
            }
        }
    }

    /// A `:` inside a plain scalar (`12:30`) is not a key separator.
    fn next_is_not_space(&self) -> bool {
        self.chars
            .get(self.pos + 1)
            .is_some_and(|c| !c.1.is_whitespace())
    }
}

/// A matrix node: `!!opencv-matrix` (YAML) / `"type_id": "opencv-matrix"` (JSON) with `rows`,
/// `cols`, `data`, or a ROS-style mapping with `rows`, `cols`, `data`, or a plain sequence.
/// Returns (rows, cols, values). Errors name `source` and `field`.
pub fn matrix(node: &Node, source: &str, field: &str) -> Result<(usize, usize, Vec<f64>), Error> {
    let bad = |what: String| Error::Format(format!("{source}: field `{field}`: {what}"));
    let numbers = |seq: &Node| -> Result<Vec<f64>, Error> {
        match seq {
            Node::Seq(items) => items
                .iter()
                .map(|n| match n {
                    Node::Scalar(s) => {
                        parse_number(s).ok_or_else(|| bad(format!("`{s}` is not a number")))
                    }
                    _ => Err(bad("expected numbers in `data`".into())),
                })
                .collect(),
            Node::Scalar(s) if s.is_empty() => Ok(Vec::new()),
            _ => Err(bad("expected a sequence of numbers".into())),
        }
    };
    match node {
        Node::Map(_) => {
            let dim = |key: &str| -> Result<usize, Error> {
                let v = node
                    .get(key)
                    .and_then(Node::as_scalar)
                    .ok_or_else(|| bad(format!("missing `{key}`")))?;
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| bad(format!("`{key}` must be a non-negative integer, got `{v}`")))
            };
            let (rows, cols) = (dim("rows")?, dim("cols")?);
            let data = numbers(
                node.get("data")
                    .ok_or_else(|| bad("missing `data`".into()))?,
            )?;
            if data.len() != rows * cols {
                return Err(bad(format!(
                    "{rows}x{cols} matrix has {} values in `data`",
                    data.len()
                )));
            }
            Ok((rows, cols, data))
        }
        Node::Seq(_) => {
            let data = numbers(node)?;
            Ok((1, data.len(), data))
        }
        Node::Scalar(s) if s.is_empty() => Ok((0, 0, Vec::new())),
        Node::Scalar(s) => Err(bad(format!("expected a matrix, got `{s}`"))),
    }
}

/// Parses a number as OpenCV writes it (`7.`, `3.2e+02`, `.5`, `-1`), rejecting NaN/inf text.
pub fn parse_number(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.is_empty()
        || t.chars()
            .any(|c| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
    {
        return None;
    }
    let v: f64 = t.parse().ok()?;
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    const OPENCV_YAML: &str = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.0e+02, 0., 3.195e+02, 0.,\n       5.0e+02, 2.395e+02, 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\nname: \"cam # 1\"\n";

    #[test]
    fn reads_opencv_yaml() {
        let n = parse(OPENCV_YAML, "cam.yml").unwrap();
        assert_eq!(n.get("image_width").unwrap().as_scalar(), Some("640"));
        let (r, c, d) =
            matrix(n.get("camera_matrix").unwrap(), "cam.yml", "camera_matrix").unwrap();
        assert_eq!((r, c), (3, 3));
        assert_eq!(d[2], 319.5);
        let (_, c, d) = matrix(n.get("distortion_coefficients").unwrap(), "cam.yml", "d").unwrap();
        assert_eq!((c, d[0]), (5, -0.1));
        assert_eq!(n.get("name").unwrap().as_scalar(), Some("cam # 1"));
    }

    #[test]
    fn reads_opencv_json_and_block_sequences() {
        let json = r#"{ "camera_matrix": { "type_id": "opencv-matrix", "rows": 1, "cols": 2, "dt": "d", "data": [ 1.5, 2.0 ] }, "n": 3 }"#;
        let n = parse(json, "c.json").unwrap();
        let (_, _, d) = matrix(n.get("camera_matrix").unwrap(), "c.json", "camera_matrix").unwrap();
        assert_eq!(d, vec![1.5, 2.0]);
        let y = parse("a:\n  - 1\n  - 2\nb:\n- x: 1\n  y: 2\n", "s.yml").unwrap();
        assert_eq!(
            y.get("a"),
            Some(&Node::Seq(vec![
                Node::Scalar("1".into()),
                Node::Scalar("2".into())
            ]))
        );
        assert_eq!(
            y.get("b").unwrap(),
            &Node::Seq(vec![Node::Map(vec![
                ("x".into(), Node::Scalar("1".into())),
                ("y".into(), Node::Scalar("2".into()))
            ])])
        );
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let n = parse(
            "m: !!opencv-matrix\n  rows: 2\n  cols: 2\n  data: [1, 2, x, 4]\n",
            "bad.yml",
        )
        .unwrap();
        let e = matrix(n.get("m").unwrap(), "bad.yml", "m")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.yml") && e.contains("`m`") && e.contains("`x`"),
            "{e}"
        );
        let n = parse("m:\n  rows: 2\n  cols: 2\n  data: [1, 2, 3]\n", "bad.yml").unwrap();
        assert!(
            matrix(n.get("m").unwrap(), "bad.yml", "m")
                .unwrap_err()
                .to_string()
                .contains("3 values")
        );
        assert!(parse("{ \"a\": [1, 2 }", "j.json").is_err());
        assert!(parse("a: 1\n   b: 2\n", "i.yml").is_err());
    }
}
