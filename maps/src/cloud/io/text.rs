//! Parallel line-oriented text parsing shared by the ascii readers.

use rayon::prelude::*;

/// Splits `body` into about `parts` pieces that end on line boundaries.
fn line_chunks(body: &[u8], parts: usize) -> Vec<(usize, usize)> {
    let mut chunks = Vec::with_capacity(parts);
    let step = body.len().div_ceil(parts.max(1)).max(1);
    let mut start = 0;
    while start < body.len() {
        let mut end = (start + step).min(body.len());
        while end < body.len() && body[end - 1] != b'\n' {
            end += 1;
        }
        chunks.push((start, end));
        start = end;
    }
    chunks
}

/// A parse failure at a zero-based line of the parsed body.
pub(crate) struct LineError {
    pub line: usize,
    pub message: String,
}

/// Parses every line of `body` in parallel with `parse`, which returns `Ok(None)` for lines to
/// skip (blank, comments). Results keep file order.
pub(crate) fn parse_lines<T, F>(body: &[u8], parse: F) -> Result<Vec<T>, LineError>
where
    T: Send,
    F: Fn(&str) -> Result<Option<T>, String> + Sync,
{
    let chunks = line_chunks(body, rayon::current_num_threads() * 8);
    let parsed: Vec<Result<Vec<T>, (usize, usize, String)>> = chunks
        .par_iter()
        .map(|&(start, end)| {
            let mut out = Vec::with_capacity((end - start) / 24 + 1);
            for (n, raw) in body[start..end].split(|&b| b == b'\n').enumerate() {
                let text = std::str::from_utf8(raw)
                    .map_err(|_| (start, n, "not valid UTF-8 text".to_owned()))?;
                match parse(text.trim()) {
                    Ok(Some(v)) => out.push(v),
                    Ok(None) => {}
                    Err(m) => return Err((start, n, m)),
                }
            }
            Ok(out)
        })
        .collect();
    let total = parsed.iter().map(|r| r.as_ref().map_or(0, Vec::len)).sum();
    let mut all = Vec::with_capacity(total);
    for part in parsed {
        match part {
            Ok(v) => all.extend(v),
            Err((start, n, message)) => {
                let before = body[..start].iter().filter(|&&b| b == b'\n').count();
                return Err(LineError {
                    line: before + n,
                    message,
                });
            }
        }
    }
    Ok(all)
}

/// Splits a line into numeric fields separated by whitespace, commas or semicolons.
pub(crate) fn fields(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c.is_ascii_whitespace() || c == ',' || c == ';')
        .filter(|s| !s.is_empty())
}

/// Byte offset just past the `count`-th newline of `body`, or `None` when it has fewer lines
/// (a final line without newline counts).
pub(crate) fn end_of_lines(body: &[u8], count: usize) -> Result<usize, usize> {
    if count == 0 {
        return Ok(0);
    }
    let mut seen = 0;
    for (i, &b) in body.iter().enumerate() {
        if b == b'\n' {
            seen += 1;
            if seen == count {
                return Ok(i + 1);
            }
        }
    }
    if seen + 1 == count && body.last().is_some_and(|&b| b != b'\n') {
        return Ok(body.len());
    }
    Err(seen + usize::from(body.last().is_some_and(|&b| b != b'\n')))
}
