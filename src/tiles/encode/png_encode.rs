//! PNG encoding with the `png` crate, the filter and deflate level chosen per kind of image
//! (docs/performance.md, bytes per tile and tile speed): colour images as 8-bit RGBA with the Sub
//! filter, the numeric encodings (Terrarium, terrain-RGB) as 8-bit RGB with one transparent
//! colour (tRNS) and the Up filter (their rows repeat the row above more than the pixel to the
//! left), both at zlib level 2: an uncached tile then stays within twice its field sampling time
//! (level 6, the `png` crate's balanced default, took 1.8–2.5 × the field's time alone for about
//! a third fewer bytes). Lossless: a decoder that expands tRNS gets the same RGBA.

/// The zlib level of every tile (module docs).
const ZLIB_LEVEL: u8 = 2;

/// Why a raster could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The pixel buffer length is not `width × height × channels`.
    #[error("pixel buffer has {len} bytes, expected {width}×{height}×{channels} = {expected}")]
    Size {
        /// Image width, pixels.
        width: u32,
        /// Image height, pixels.
        height: u32,
        /// Bytes per pixel.
        channels: usize,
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
    check_size(width, height, rgba.len(), 4)?;
    encode(
        width,
        height,
        rgba,
        png::ColorType::Rgba,
        png::Filter::Sub,
        None,
    )
}

/// Encode RGB8 pixels whose colour `transparent` means "no value" as an RGB PNG with that colour
/// transparent (tRNS): what an RGBA image with alpha 0 exactly there and 255 elsewhere decodes to,
/// in three bytes per pixel.
pub fn encode_rgb_keyed(
    width: u32,
    height: u32,
    rgb: &[u8],
    transparent: [u8; 3],
) -> Result<Vec<u8>, PngError> {
    check_size(width, height, rgb.len(), 3)?;
    encode(
        width,
        height,
        rgb,
        png::ColorType::Rgb,
        png::Filter::Up,
        Some(transparent),
    )
}

fn check_size(width: u32, height: u32, len: usize, channels: usize) -> Result<(), PngError> {
    let expected = width as usize * height as usize * channels;
    if len != expected || width == 0 || height == 0 {
        return Err(PngError::Size {
            width,
            height,
            channels,
            len,
            expected,
        });
    }
    Ok(())
}

fn encode(
    width: u32,
    height: u32,
    pixels: &[u8],
    color: png::ColorType,
    filter: png::Filter,
    transparent: Option<[u8; 3]>,
) -> Result<Vec<u8>, PngError> {
    let mut out = Vec::with_capacity(4096);
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_deflate_compression(png::DeflateCompression::Level(ZLIB_LEVEL));
        enc.set_filter(filter);
        if let Some([r, g, b]) = transparent {
            // tRNS of an 8-bit RGB image: one 16-bit sample per channel.
            enc.set_trns(vec![0, r, 0, g, 0, b]);
        }
        let mut w = enc.write_header()?;
        w.write_image_data(pixels)?;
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
    fn a_keyed_rgb_image_decodes_to_the_rgba_it_stands_for() {
        let (w, h) = (4u32, 3u32);
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                if i % 5 == 0 {
                    [0, 0, 0]
                } else {
                    [(i * 7) as u8, 1, (i * 3) as u8]
                }
            })
            .collect();
        let bytes = encode_rgb_keyed(w, h, &rgb, [0, 0, 0]).unwrap();
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgba);
        let want: Vec<u8> = rgb
            .chunks(3)
            .flat_map(|p| match p {
                [0, 0, 0] => [0, 0, 0, 0],
                [r, g, b] => [*r, *g, *b, 255],
                _ => unreachable!(),
            })
            .collect();
        assert_eq!(&buf[..info.buffer_size()], &want[..]);
    }

    #[test]
    fn wrong_buffer_size_is_an_error() {
        assert!(matches!(
            encode_rgba(2, 2, &[0; 15]),
            Err(PngError::Size { expected: 16, .. })
        ));
        assert!(matches!(
            encode_rgb_keyed(2, 2, &[0; 16], [0, 0, 0]),
            Err(PngError::Size { expected: 12, .. })
        ));
    }
}
