//! Strong entity tags for tile and raster responses: a hash of the bytes served, so equal content
//! always has equal tags across restarts (FNV-1a 64, fixed constants; unlike `std`'s hasher it
//! is stable across Rust versions), and `If-None-Match` matching (RFC 9110 §13.1.2).

/// The quoted strong ETag of `bytes`, e.g. `"\"af63bd4c8601b7df\""`.
pub fn etag_of(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("\"{h:016x}\"")
}

/// Whether an `If-None-Match` header value matches `etag`: `*`, or any listed tag equal to it
/// (weak comparison: a `W/` prefix is ignored).
pub fn if_none_match_hits(header: &str, etag: &str) -> bool {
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
    }
}
