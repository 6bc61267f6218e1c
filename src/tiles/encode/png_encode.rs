//! PNG encoding of RGBA rasters with the `png` crate (8-bit RGBA, adaptive filtering, fast
//! deflate): the same 256×256 tile is ~2 KB this way versus ~100 KB through `image`.

/// Why a raster could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The pixel buffer length is not `width × height × 4`.
    #[error("RGBA buffer has {len} bytes, expected {width}×{height}×4 = {expected}")]
    Size {
        /// Image width, pixels.
        width: u32,
        /// Image height, pixels.
        height: u32,
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        expected: usize,
    },
    /// The encoder failed.
    #[error("PNG encoding failed: {0}")]
    Encode(#[from] png::EncodingError),
}

/// Encode straight-alpha RGBA8 pixels (row-major, top row first) as a PNG file in memory.
pub fn encode_rgba(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>, PngError> {
    let expected = width as usize * height as usize * 4;
    if rgba.len() != expected || width == 0 || height == 0 {
        return Err(PngError::Size {
            width,
            height,
            len: rgba.len(),
            expected,
        });
    }
    let mut out = Vec::with_capacity(4096);
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header()?;
        w.write_image_data(rgba)?;
        w.finish()?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_the_decoder() {
        let (w, h) = (3u32, 2u32);
        let px: Vec<u8> = (0..w * h * 4).map(|i| (i * 7) as u8).collect();
        let bytes = encode_rgba(w, h, &px).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (w, h));
        assert_eq!(&buf[..info.buffer_size()], &px[..]);
    }

    #[test]
    fn wrong_buffer_size_is_an_error() {
        assert!(matches!(
            encode_rgba(2, 2, &[0; 15]),
            Err(PngError::Size { expected: 16, .. })
        ));
    }
}
