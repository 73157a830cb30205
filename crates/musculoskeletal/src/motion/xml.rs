//! Reading OpenSim XML documents (external loads, tool setups) with errors that name the file,
//! the line and the element path.

use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::error::{MotionError, Result};

/// Reads a file to a string.
pub(crate) fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| MotionError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses XML text. Tag names with `::` (found in some OpenSim examples, e.g.
/// `<HuntCrossleyForce::ContactParametersSet>`) are not well-formed XML and are reported with
/// their position.
pub(crate) fn parse<'a>(path: &Path, text: &'a str) -> Result<Document<'a>> {
    if let Some(at) = find_invalid_tag(text) {
        let (line, column) = line_col(text, at);
        let name: String = text[at + 1..]
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/')
            .collect();
        return Err(MotionError::Xml {
            path: path.to_path_buf(),
            line,
            column,
            message: format!("invalid tag name `{name}` (`::` is not allowed in XML names)"),
        });
    }
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    Document::parse_with_options(text, opts).map_err(|e| {
        let pos = e.pos();
        MotionError::Xml {
            path: path.to_path_buf(),
            line: pos.row,
            column: pos.col,
            message: e.to_string(),
        }
    })
}

/// Byte offset of the `<` of the first start or end tag whose name contains `::`, outside
/// comments.
fn find_invalid_tag(text: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut i = 0;
    while let Some(off) = text[i..].find('<') {
        let at = i + off;
        let rest = &text[at..];
        if rest.starts_with("<!--") {
            i = at + rest.find("-->").map_or(rest.len(), |e| e + 3);
            continue;
        }
        let name_start = if rest.starts_with("</") {
            at + 2
        } else {
            at + 1
        };
        let mut end = name_start;
        while end < bytes.len() && !bytes[end].is_ascii_whitespace() && !b"/>".contains(&bytes[end])
        {
            end += 1;
        }
        if text[name_start..end].contains("::") {
            return Some(at);
        }
        i = at + 1;
    }
    None
}

fn line_col(text: &str, at: usize) -> (u32, u32) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(at, |p| at - p - 1) + 1;
    (line as u32, column as u32)
}

/// A parsed document and its file, for error locations.
#[derive(Clone, Copy)]
pub(crate) struct Ctx<'a, 'input> {
    pub path: &'a Path,
    pub doc: &'a Document<'input>,
}

impl<'a, 'input> Ctx<'a, 'input> {
    pub fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    /// `ExternalLoads/objects/ExternalForce[right_foot]/applied_to_body`.
    pub fn element_path(&self, node: Node) -> String {
        crate::xml::element_path(node)
    }

    pub fn err(&self, node: Node, message: impl Into<String>) -> MotionError {
        MotionError::Element {
            path: self.path.to_path_buf(),
            line: self.line(node),
            element: self.element_path(node),
            message: message.into(),
        }
    }

    /// The tool/set element `tag`: the document root itself or a child of `OpenSimDocument`.
    pub fn top(&self, tag: &str) -> Result<Node<'a, 'input>> {
        let root = self.doc.root_element();
        if root.tag_name().name() == tag {
            return Ok(root);
        }
        child(root, tag).ok_or_else(|| {
            self.err(
                root,
                format!("no <{tag}> element (found <{}>)", first_child_name(root)),
            )
        })
    }

    /// Trimmed text of child `tag`; `None` when absent, empty, or OpenSim's `Unassigned`.
    pub fn text(&self, node: Node<'a, 'input>, tag: &str) -> Option<&'a str> {
        child(node, tag)
            .map(|c| c.text().unwrap_or("").trim())
            .filter(|s| !s.is_empty() && *s != "Unassigned")
    }

    /// A numeric child; `Inf`/`infinity` are accepted, NaN is an error.
    pub fn f64_opt(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<f64>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        let s = c.text().unwrap_or("").trim();
        if s.is_empty() {
            return Ok(None);
        }
        parse_number(s).map(Some).map_err(|m| self.err(c, m))
    }

    /// A list of numbers.
    pub fn f64_list(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<Vec<f64>>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        c.text()
            .unwrap_or("")
            .split_whitespace()
            .map(parse_number)
            .collect::<std::result::Result<Vec<f64>, String>>()
            .map(Some)
            .map_err(|m| self.err(c, m))
    }

    /// An integer child.
    pub fn i64_opt(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<i64>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        let s = c.text().unwrap_or("").trim();
        if s.is_empty() {
            return Ok(None);
        }
        s.parse()
            .map(Some)
            .map_err(|_| self.err(c, format!("expected an integer, found `{s}`")))
    }

    /// `true`/`false` child.
    pub fn bool_opt(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<bool>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        match c.text().unwrap_or("").trim() {
            "" => Ok(None),
            "true" | "TRUE" | "True" | "1" => Ok(Some(true)),
            "false" | "FALSE" | "False" | "0" => Ok(Some(false)),
            other => Err(self.err(c, format!("expected true or false, found `{other}`"))),
        }
    }

    /// A file-name child resolved against `dir`.
    pub fn path(&self, node: Node<'a, 'input>, tag: &str, dir: &Path) -> Option<PathBuf> {
        self.text(node, tag).map(|s| dir.join(s))
    }
}

fn first_child_name(node: Node) -> String {
    node.children()
        .find(|c| c.is_element())
        .map(|c| c.tag_name().name().to_string())
        .unwrap_or_else(|| node.tag_name().name().to_string())
}

/// Parses a number as OpenSim writes them (`Inf`, `-infinity` allowed); NaN is refused.
pub(crate) fn parse_number(s: &str) -> std::result::Result<f64, String> {
    let v = match s.to_ascii_lowercase().as_str() {
        "inf" | "+inf" | "infinity" | "+infinity" => f64::INFINITY,
        "-inf" | "-infinity" => f64::NEG_INFINITY,
        _ => s
            .parse::<f64>()
            .map_err(|_| format!("expected a number, found `{s}`"))?,
    };
    if v.is_nan() {
        return Err(format!("value `{s}` is not a number"));
    }
    Ok(v)
}

/// First child element with this tag.
pub(crate) fn child<'a, 'input>(node: Node<'a, 'input>, tag: &str) -> Option<Node<'a, 'input>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

/// The directory of a file, for resolving relative paths (`.` for a bare file name).
pub(crate) fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
