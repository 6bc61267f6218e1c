//! Entity tags for tile and raster responses: a hash of the bytes served (strong), or of a tile's
//! pixels (weak: its PNG is re-encoded once, smaller, with the same pixels; RFC 9110 §8.8.1), so
//! equal content always has equal tags across restarts (FNV-1a 64, fixed constants; unlike
//! `std`'s hasher it is stable across Rust versions), and `If-None-Match` matching (RFC 9110
//! §13.1.2).

fn fnv1a_64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The quoted strong ETag of `bytes`, e.g. `"\"af63bd4c8601b7df\""`.
pub fn etag_of(bytes: &[u8]) -> String {
    format!("\"{:016x}\"", fnv1a_64(bytes))
}

/// The weak ETag of an image whose pixels are `pixels`, e.g. `W/"af63bd4c8601b7df"`.
pub fn weak_etag_of(pixels: &[u8]) -> String {
    format!("W/{}", etag_of(pixels))
}

/// Whether an `If-None-Match` header value matches `etag`: `*`, or any listed tag equal to it
/// (weak comparison: a `W/` prefix on either is ignored).
pub fn if_none_match_hits(header: &str, etag: &str) -> bool {
    let etag = etag.trim_start_matches("W/");
    header
        .split(',')
        .map(|t| t.trim())
        .any(|t| t == "*" || t.trim_start_matches("W/") == etag)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_reference_vectors() {
        // FNV-1a 64 test vectors (Fowler/Noll/Vo reference): "" and "a".
        assert_eq!(etag_of(b""), "\"cbf29ce484222325\"");
        assert_eq!(etag_of(b"a"), "\"af63dc4c8601ec8c\"");
    }

    #[test]
    fn if_none_match_lists_and_wildcards() {
        let e = etag_of(b"tile");
        assert!(if_none_match_hits(&e, &e));
        assert!(if_none_match_hits(&format!("\"x\", W/{e}"), &e));
        assert!(if_none_match_hits("*", &e));
        assert!(!if_none_match_hits("\"0000\"", &e));
        let w = weak_etag_of(b"tile");
        assert_eq!(w, format!("W/{e}"));
        assert!(if_none_match_hits(&w, &w) && if_none_match_hits(&e, &w));
    }
}
