//! The binary glTF (GLB) container: a 12-byte header, a JSON chunk and an
//! optional BIN chunk. Parsed here with checked arithmetic (the `gltf`
//! crate's parser underflows on a header length below 12).

/// GLB magic, `glTF`.
pub(crate) const MAGIC: &[u8; 4] = b"glTF";
const JSON: &[u8; 4] = b"JSON";
const BIN: &[u8; 4] = b"BIN\0";

/// The JSON chunk and the BIN chunk (if any) of a GLB file, or what is wrong.
pub(crate) fn split(data: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let word = |at: usize| -> Option<u32> {
        let b = data.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    if data.get(..4) != Some(MAGIC.as_slice()) {
        return Err("not a GLB file (no glTF magic)".into());
    }
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err("the GLB header is truncated".into());
    };
    if version != 2 {
        return Err(format!("GLB version {version} is not supported (only 2)"));
    }
    let length = length as usize;
    if length < 12 || length > data.len() {
        return Err(format!(
            "the GLB header declares {length} bytes, the file has {}",
            data.len()
        ));
    }
    let data = &data[..length];
    // Chunks: (length, type, bytes) from offset 12 on.
    let chunk = |at: usize| -> Result<Option<Chunk>, String> {
        if at >= data.len() {
            return Ok(None);
        }
        let len = word(at).ok_or("a GLB chunk header is truncated")? as usize;
        let ty: &[u8; 4] = data
            .get(at + 4..at + 8)
            .and_then(|t| t.try_into().ok())
            .ok_or("a GLB chunk header is truncated")?;
        let body = data
            .get(at + 8..)
            .and_then(|rest| rest.get(..len))
            .ok_or_else(|| format!("a GLB chunk of {len} bytes runs past the end of the file"))?;
        Ok(Some((ty, body, at + 8 + len)))
    };
    let Some((ty, json, next)) = chunk(12)? else {
        return Err("the GLB file has no JSON chunk".into());
    };
    if ty != JSON {
        return Err("the first GLB chunk is not JSON".into());
    }
    let bin = match chunk(next)? {
        Some((ty, body, _)) if ty == BIN => Some(body),
        _ => None, // unknown chunk types are ignored, as the spec says
    };
    Ok((json, bin))
}

/// A GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded,
/// left out when empty).
pub(crate) fn assemble(mut json: Vec<u8>, mut bin: Vec<u8>) -> Vec<u8> {
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = 12 + 8 + json.len() + bin_chunk;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(JSON);
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(BIN);
        out.extend_from_slice(&bin);
    }
    out
}

/// A GLB chunk: its type, its bytes, and where the next chunk starts.
type Chunk<'a> = (&'a [u8; 4], &'a [u8], usize);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_bad_headers() {
        let g = assemble(b"{}".to_vec(), vec![1, 2, 3]);
        assert_eq!(g.len() % 4, 0);
        let (json, bin) = split(&g).unwrap();
        assert_eq!(json, b"{}  ");
        assert_eq!(bin, Some(&[1u8, 2, 3, 0][..]));
        assert!(split(b"glTF\x02\x00\x00\x00\x04\x00\x00\x00").is_err());
        assert!(split(b"glTF\x01\x00\x00\x00\x0c\x00\x00\x00").is_err());
        assert!(split(b"glTF\x02\x00").is_err());
        let mut long = g.clone();
        long[12] = 0xff; // JSON chunk longer than the file
        assert!(split(&long).is_err());
    }
}
