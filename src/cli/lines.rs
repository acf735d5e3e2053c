//! Stdin's lines in, text or JSON lines out: what the line-by-line commands (`fk`, `ik`,
//! `shared`, `plan`, `check-collision`) share.

use std::io::{BufRead, Read, Write};

use anyhow::{Context, Result, anyhow, bail};

/// The fields of a `shared` or `plan` line.
pub const TASK_FIELDS: &str =
    "{\"init\": [7 numbers], \"goal\": [7 numbers], \"method\": \"A\"|\"R\"|\"JR\"|\"JO\"}";

/// The longest stdin line read, in bytes (a task line is well under a kilobyte).
const MAX_LINE: u64 = 1 << 20;

/// Writes a line to stdout, as an error rather than a panic when the reader has gone.
pub fn say(line: impl std::fmt::Display) -> Result<()> {
    writeln!(std::io::stdout().lock(), "{line}")?;
    Ok(())
}

/// The JSON text of `value` with every object's keys in alphabetical order (serde_json's `Value`
/// keeps its maps sorted), as the line-by-line commands have always printed it.
pub fn sorted_json(value: &impl serde::Serialize) -> Result<String> {
    Ok(serde_json::to_value(value)?.to_string())
}

/// Stdin's lines with their 1-based numbers, without the line end. Each line is decoded on its
/// own, so bytes that are not UTF-8, or a line past [`MAX_LINE`], are refused naming their line.
pub fn stdin_lines() -> impl Iterator<Item = Result<(usize, String)>> {
    let mut stdin = std::io::stdin().lock();
    let mut n = 0;
    std::iter::from_fn(move || {
        let mut buf = Vec::new();
        match stdin
            .by_ref()
            .take(MAX_LINE + 1)
            .read_until(b'\n', &mut buf)
        {
            Ok(0) => None,
            Err(e) => Some(Err(anyhow!(e).context("cannot read stdin"))),
            Ok(len) => {
                n += 1;
                if len as u64 > MAX_LINE {
                    return Some(Err(anyhow!("<stdin>:{n}: longer than {MAX_LINE} bytes")));
                }
                if buf.last() == Some(&b'\n') {
                    buf.pop();
                    if buf.last() == Some(&b'\r') {
                        buf.pop();
                    }
                }
                Some(String::from_utf8(buf).map(|s| (n, s)).map_err(|e| {
                    anyhow!(
                        "<stdin>:{n}: not UTF-8 (byte {})",
                        e.utf8_error().valid_up_to() + 1
                    )
                }))
            }
        }
    })
}

/// Calls `f` on every non-empty stdin line (1-based line number), writing what it returns.
pub fn each_line(mut f: impl FnMut(usize, &str) -> Result<String>) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in stdin_lines() {
        let (n, line) = line?;
        if line.trim().is_empty() {
            continue;
        }
        let s = f(n, &line).with_context(|| format!("<stdin>:{n}"))?;
        writeln!(out, "{s}")?;
    }
    out.flush()?;
    Ok(())
}

/// Refuses a line that is not a JSON object: serde reads a struct from an array of its fields
/// too, which would take `[[..], [..]]` for `{"init": [..], "goal": [..]}`.
pub fn expect_object(line: &str, expected: &str) -> Result<()> {
    if line.trim_start().starts_with('{') {
        Ok(())
    } else {
        bail!("expected a JSON object {expected}")
    }
}

/// A line's JSON array of finite numbers.
pub fn parse_numbers(line: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = serde_json::from_str(line).context("expected a JSON array of numbers")?;
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("value {i} is not finite");
    }
    Ok(v)
}

/// Numbers as the text output prints them: nine decimals, space-separated.
pub fn fmt_numbers(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.9}"))
        .collect::<Vec<_>>()
        .join(" ")
}
