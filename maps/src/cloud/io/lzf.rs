//! LZF decompression (liblzf format, as used by PCD `binary_compressed`). The format is a
//! dozen lines; the crates that offer it bind the C library, so it is written here.

/// Largest output per input byte of the LZF format (a 3-byte back reference of 264 bytes).
const MAX_EXPANSION: usize = 88;

/// Decompresses `input` into exactly `expected` bytes, or says why it cannot.
pub(crate) fn decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    // The most one control byte can produce is a long back reference: 3 bytes for 264.
    if expected > input.len().saturating_mul(MAX_EXPANSION) {
        return Err(format!(
            "the announced {expected} bytes cannot come from {} compressed bytes (LZF expands at most {MAX_EXPANSION}x)",
            input.len()
        ));
    }
    let mut out = Vec::with_capacity(expected);
    let mut ip = 0;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            // Literal run of ctrl + 1 bytes.
            let len = ctrl + 1;
            let lit = input
                .get(ip..ip + len)
                .ok_or("literal run past the end of the compressed data")?;
            if out.len() + len > expected {
                return Err(format!(
                    "data decompresses to more than the announced {expected} bytes"
                ));
            }
            out.extend_from_slice(lit);
            ip += len;
        } else {
            // Back reference: length in the top 3 bits (7 = extended), 13-bit offset.
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or("truncated back reference")? as usize;
                ip += 1;
            }
            let low = *input.get(ip).ok_or("truncated back reference")? as usize;
            ip += 1;
            let back = ((ctrl & 0x1f) << 8) + low + 1;
            let len = len + 2;
            if back > out.len() {
                return Err(format!(
                    "back reference {back} bytes before the start of the output"
                ));
            }
            if out.len() + len > expected {
                return Err(format!(
                    "data decompresses to more than the announced {expected} bytes"
                ));
            }
            let from = out.len() - back;
            // Overlapping copies repeat the pattern, so copy byte by byte.
            for k in 0..len {
                let b = out[from + k];
                out.push(b);
            }
        }
    }
    if out.len() != expected {
        return Err(format!(
            "data decompresses to {} bytes, header announces {expected}",
            out.len()
        ));
    }
    Ok(out)
}

/// LZF compression (greedy, 3-byte hash), so the PCD writer can emit `binary_compressed`
/// files that PCL reads.
pub(crate) fn compress(input: &[u8]) -> Vec<u8> {
    const HLOG: usize = 14;
    const MAX_OFF: usize = 1 << 13;
    const MAX_REF: usize = (1 << 8) + (1 << 3);
    let mut out = Vec::with_capacity(input.len() / 2 + 16);
    let mut table = vec![usize::MAX; 1 << HLOG];
    let mut lit_start = 0;
    let flush = |out: &mut Vec<u8>, lits: &[u8]| {
        for chunk in lits.chunks(32) {
            out.push((chunk.len() - 1) as u8);
            out.extend_from_slice(chunk);
        }
    };
    let mut ip = 0;
    while ip + 2 < input.len() {
        let h =
            ((input[ip] as usize) << 16 | (input[ip + 1] as usize) << 8 | input[ip + 2] as usize)
                .wrapping_mul(2654435761)
                >> (32 - HLOG)
                & ((1 << HLOG) - 1);
        let cand = table[h];
        table[h] = ip;
        if cand != usize::MAX && ip - cand <= MAX_OFF && input[cand..cand + 3] == input[ip..ip + 3]
        {
            let max = (input.len() - ip).min(MAX_REF);
            let mut len = 3;
            while len < max && input[cand + len] == input[ip + len] {
                len += 1;
            }
            flush(&mut out, &input[lit_start..ip]);
            let off = ip - cand - 1;
            let l = len - 2;
            if l < 7 {
                out.push(((l << 5) | (off >> 8)) as u8);
            } else {
                out.push(((7 << 5) | (off >> 8)) as u8);
                out.push((l - 7) as u8);
            }
            out.push((off & 0xff) as u8);
            ip += len;
            lit_start = ip;
        } else {
            ip += 1;
        }
    }
    flush(&mut out, &input[lit_start..]);
    out
}
