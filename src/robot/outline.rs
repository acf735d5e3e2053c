//! A cheap pass over URDF text before the XML parser sees it: how deep the elements nest (the
//! parser recurses once per level, so a file nested tens of thousands deep would overflow the
//! stack), which element is the root, and which top-level `<joint>`s have a `<limit>` child (the
//! parser fills a missing one with zeros, which cannot be told from a written one).
//!
//! It is a tokenizer, not a validator: comments, CDATA, processing instructions and the DOCTYPE
//! are skipped, quoted attribute values may hold `>`, and anything it cannot make sense of is left
//! for the parser to report.

/// The deepest element nesting accepted. A URDF nests about five levels (robot, link, collision,
/// geometry, mesh); the limit leaves room for extensions (`<gazebo>` blocks and the like).
pub const MAX_DEPTH: usize = 100;

/// What the pass found.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Outline {
    /// The first element's name (local part, without a namespace prefix); `None` for a text
    /// with no element.
    pub root: Option<String>,
    /// For each `<joint>` child of the root, in file order: whether it has a `<limit>` child.
    pub joint_has_limit: Vec<bool>,
}

/// Too deep: the nesting reached `MAX_DEPTH + 1` at 1-based `line`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooDeep {
    pub line: usize,
}

/// The local part of a tag name (`xacro:joint` is `joint`).
fn local(name: &str) -> &str {
    name.rsplit(':').next().unwrap_or(name)
}

/// Index just past the first `pat` at or after `from`, or the end of `b`.
fn skip_past(b: &[u8], from: usize, pat: &[u8]) -> usize {
    b[from.min(b.len())..]
        .windows(pat.len())
        .position(|w| w == pat)
        .map_or(b.len(), |p| from + p + pat.len())
}

/// Index just past the `>` closing a tag that starts at `from`, stepping over quoted values; the
/// bool says whether the tag ends in `/>`.
fn tag_end(b: &[u8], from: usize) -> (usize, bool) {
    let mut i = from;
    let mut quote = None;
    while i < b.len() {
        let c = b[i];
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == b'"' || c == b'\'' => quote = Some(c),
            None if c == b'>' => return (i + 1, i > from && b[i - 1] == b'/'),
            None => {}
        }
        i += 1;
    }
    (b.len(), false)
}

/// Index just past a `<!DOCTYPE ...>`, whose internal subset `[...]` may hold `>`.
fn doctype_end(b: &[u8], from: usize) -> usize {
    let mut depth = 0usize;
    for (i, &c) in b.iter().enumerate().skip(from) {
        match c {
            b'[' => depth += 1,
            b']' => depth = depth.saturating_sub(1),
            b'>' if depth == 0 => return i + 1,
            _ => {}
        }
    }
    b.len()
}

/// Scans `text` in one pass (linear in its length).
pub fn outline(text: &str) -> Result<Outline, TooDeep> {
    let b = text.as_bytes();
    let mut out = Outline::default();
    // names of the open elements, outermost first
    let mut open: Vec<&str> = Vec::new();
    let mut i = 0;
    while let Some(p) = b[i..].iter().position(|&c| c == b'<') {
        let start = i + p;
        let rest = &b[start..];
        i = if rest.starts_with(b"<!--") {
            skip_past(b, start + 4, b"-->")
        } else if rest.starts_with(b"<![CDATA[") {
            skip_past(b, start + 9, b"]]>")
        } else if rest.starts_with(b"<?") {
            skip_past(b, start + 2, b"?>")
        } else if rest.starts_with(b"<!") {
            doctype_end(b, start + 2)
        } else if rest.starts_with(b"</") {
            open.pop();
            tag_end(b, start + 2).0
        } else {
            let name_len = rest[1..]
                .iter()
                .position(|c| c.is_ascii_whitespace() || *c == b'/' || *c == b'>')
                .unwrap_or(rest.len() - 1);
            // the text is a &str and the name ends at an ASCII byte, so this is a char boundary
            let name = local(&text[start + 1..start + 1 + name_len]);
            let (end, self_closing) = tag_end(b, start + 1 + name_len);
            match open.as_slice() {
                [] if out.root.is_none() => out.root = Some(name.to_string()),
                [_] if name == "joint" => out.joint_has_limit.push(false),
                [_, parent] if *parent == "joint" && name == "limit" => {
                    if let Some(last) = out.joint_has_limit.last_mut() {
                        *last = true;
                    }
                }
                _ => {}
            }
            if !self_closing {
                open.push(name);
                if open.len() > MAX_DEPTH {
                    let line = 1 + b[..start].iter().filter(|&&c| c == b'\n').count();
                    return Err(TooDeep { line });
                }
            }
            end
        };
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_root_and_the_limits() {
        let t = r#"<?xml version="1.0"?>
        <!DOCTYPE robot [ <!ENTITY x "a>b"> ]>
        <!-- <html> <joint> -->
        <robot name="r" a='x>y'>
          <link name="a"/>
          <joint name="j1" type="revolute"><limit lower="0" upper="1"/></joint>
          <joint name="j2" type="fixed"><![CDATA[<limit/>]]><origin/></joint>
          <xacro:joint name="j3"><limit/></xacro:joint>
          <gazebo><joint><limit/></joint></gazebo>
        </robot>"#;
        let o = outline(t).unwrap();
        assert_eq!(o.root.as_deref(), Some("robot"));
        assert_eq!(o.joint_has_limit, vec![true, false, true]);
        assert_eq!(
            outline("<html><body/></html>").unwrap().root.as_deref(),
            Some("html")
        );
        assert_eq!(outline("no markup").unwrap().root, None);
    }

    #[test]
    fn refuses_deep_nesting_with_its_line() {
        let ok = "<a>".repeat(MAX_DEPTH) + &"</a>".repeat(MAX_DEPTH);
        assert!(outline(&ok).is_ok());
        let deep = "<robot>\n".to_string() + &"<a>".repeat(20_000);
        assert_eq!(outline(&deep), Err(TooDeep { line: 2 }));
        // self-closing and closed elements do not add up
        let flat = "<robot>".to_string() + &"<a/><b></b>".repeat(20_000) + "</robot>";
        assert!(outline(&flat).is_ok());
    }
}
