//! Small helpers over `roxmltree` that turn every problem into an error naming the file, the
//! line and the element path.

use std::path::Path;
use std::str::FromStr;

use roxmltree::{Document, Node};

use crate::error::{MusculoskeletalError, Result};

/// Reads and parses an XML file.
pub(crate) fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| MusculoskeletalError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses XML text, mapping parser errors to [`MusculoskeletalError::Xml`].
pub(crate) fn parse<'a>(path: &Path, text: &'a str) -> Result<Document<'a>> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    Document::parse_with_options(text, opts).map_err(|e| {
        let pos = e.pos();
        MusculoskeletalError::Xml {
            path: path.to_path_buf(),
            line: pos.row,
            column: pos.col,
            message: e.to_string(),
        }
    })
}

/// The document being read, for error locations.
#[derive(Clone, Copy)]
pub(crate) struct Ctx<'a, 'input> {
    pub path: &'a Path,
    pub doc: &'a Document<'input>,
}

impl<'a, 'input> Ctx<'a, 'input> {
    pub fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    /// `Model/BodySet/objects/Body[femur_r]/mass`.
    pub fn element_path(&self, node: Node) -> String {
        element_path(node)
    }

    pub fn err(&self, node: Node, message: impl Into<String>) -> MusculoskeletalError {
        MusculoskeletalError::Element {
            path: self.path.to_path_buf(),
            line: self.line(node),
            element: self.element_path(node),
            message: message.into(),
        }
    }

    pub fn unsupported(&self, node: Node, what: &'static str) -> MusculoskeletalError {
        MusculoskeletalError::Unsupported {
            path: self.path.to_path_buf(),
            line: self.line(node),
            element: self.element_path(node),
            what,
            class: node.tag_name().name().to_string(),
        }
    }

    /// Trimmed text of the first child element `tag`, if present.
    pub fn text(&self, node: Node<'a, 'input>, tag: &str) -> Option<&'a str> {
        child(node, tag).map(|c| c.text().unwrap_or("").trim())
    }

    /// A required numeric child.
    pub fn f64_req(&self, node: Node<'a, 'input>, tag: &str) -> Result<f64> {
        match self.f64_opt(node, tag)? {
            Some(v) => Ok(v),
            None => Err(self.err(node, format!("missing <{tag}>"))),
        }
    }

    /// An optional numeric child; non-finite values are errors.
    pub fn f64_opt(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<f64>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        let s = c.text().unwrap_or("").trim();
        parse_finite(s).map(Some).map_err(|m| self.err(c, m))
    }

    /// An optional numeric child that may be ±infinity (`Inf`, `-Inf`) but not NaN.
    pub fn f64_or_inf(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<f64>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        let s = c.text().unwrap_or("").trim();
        match f64::from_str(s) {
            Ok(v) if !v.is_nan() => Ok(Some(v)),
            _ => Err(self.err(c, format!("expected a number or ±Inf, found `{s}`"))),
        }
    }

    /// A list of numbers (`<x>0 1 2</x>`); all must be finite.
    pub fn f64_list(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<Vec<f64>>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        numbers(c.text().unwrap_or(""))
            .map(Some)
            .map_err(|m| self.err(c, m))
    }

    /// A list of exactly `N` numbers.
    pub fn f64_array<const N: usize>(
        &self,
        node: Node<'a, 'input>,
        tag: &str,
    ) -> Result<Option<[f64; N]>> {
        let Some(v) = self.f64_list(node, tag)? else {
            return Ok(None);
        };
        let c = child(node, tag).unwrap_or(node);
        v.try_into()
            .map(Some)
            .map_err(|v: Vec<f64>| self.err(c, format!("expected {N} numbers, found {}", v.len())))
    }

    /// `true`/`false` child (OpenSim writes lower case; 0/1 accepted).
    pub fn bool_opt(&self, node: Node<'a, 'input>, tag: &str) -> Result<Option<bool>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        match c.text().unwrap_or("").trim() {
            "true" | "TRUE" | "True" | "1" => Ok(Some(true)),
            "false" | "FALSE" | "False" | "0" => Ok(Some(false)),
            other => Err(self.err(c, format!("expected true or false, found `{other}`"))),
        }
    }
}

/// Element path from the document root with component names in brackets, without the
/// `OpenSimDocument` wrapper: `Model/BodySet/objects/Body[femur_r]/mass`. Shared by every
/// reader of OpenSim XML in the crate, so all errors name elements alike.
pub(crate) fn element_path(node: Node) -> String {
    let mut parts: Vec<String> = node
        .ancestors()
        .filter(|n| n.is_element())
        .map(|n| match n.attribute("name") {
            Some(name) => format!("{}[{name}]", n.tag_name().name()),
            None => n.tag_name().name().to_string(),
        })
        .collect();
    parts.reverse();
    if parts.len() > 1 && parts[0] == "OpenSimDocument" {
        parts.remove(0);
    }
    parts.join("/")
}

/// First child element with this tag.
pub(crate) fn child<'a, 'input>(node: Node<'a, 'input>, tag: &str) -> Option<Node<'a, 'input>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

/// Child elements.
pub(crate) fn elements<'a, 'input>(
    node: Node<'a, 'input>,
) -> impl Iterator<Item = Node<'a, 'input>> {
    node.children().filter(|c| c.is_element())
}

/// The element children of `<tag><objects>…</objects></tag>` (OpenSim's Set layout).
pub(crate) fn set_objects<'a, 'input>(node: Node<'a, 'input>, tag: &str) -> Vec<Node<'a, 'input>> {
    child(node, tag)
        .and_then(|s| child(s, "objects"))
        .map(|o| elements(o).collect())
        .unwrap_or_default()
}

fn parse_finite(s: &str) -> std::result::Result<f64, String> {
    let v = f64::from_str(s).map_err(|_| format!("expected a number, found `{s}`"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("value {s} is not finite"))
    }
}

/// Whitespace-separated finite numbers.
pub(crate) fn numbers(s: &str) -> std::result::Result<Vec<f64>, String> {
    s.split_whitespace().map(parse_finite).collect()
}
