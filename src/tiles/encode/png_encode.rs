//! PNG encoding with the `png` crate, the filter chosen per kind of image (docs/performance.md,
//! bytes per tile): colour images as 8-bit RGBA with the Sub filter, the numeric encodings
//! (Terrarium, terrain-RGB) as 8-bit RGB with one transparent colour (tRNS) and the Up filter
//! (their rows repeat the row above more than the pixel to the left). Two efforts: [`Effort::Fast`]
//! (fdeflate, under a millisecond a tile) answers a tile's first request, [`Effort::Small`] (zlib
//! level 6, a third of the bytes for 10–25 × the time) is what a tile is re-encoded to off the
//! request path (`tiles::serve::polish`). Lossless: a decoder that expands tRNS gets the same RGBA.

/// How hard the deflate stream is worked (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effort {
    /// fdeflate: fastest, about 2.5 × the bytes of [`Effort::Small`].
    Fast,
    /// zlib level 6: the smallest this crate makes in reasonable time.
    Small,
}

/// How an image's bytes are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Straight-alpha RGBA8.
    Rgba,
    /// RGB8, the given colour meaning "no value" (transparent through tRNS).
    RgbKeyed([u8; 3]),
}

/// An image to encode: row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pixels {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Channel layout of `data`.
    pub layout: Layout,
    /// `width × height` pixels of the layout's channels.
    pub data: Vec<u8>,
}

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

impl Pixels {
    /// RGB pixels of `encode`(value), `(0, 0, 0)` (transparent) where there is no value: the
    /// numeric tiles' layout (Terrarium, terrain-RGB). `encode` must never give `(0, 0, 0)` for a
    /// value it is given.
    pub fn keyed_rgb(
        width: u32,
        height: u32,
        values: impl Iterator<Item = Option<f64>>,
        encode: fn(f64) -> [u8; 3],
    ) -> Self {
        Pixels {
            width,
            height,
            layout: Layout::RgbKeyed([0, 0, 0]),
            data: values.flat_map(|v| v.map_or([0, 0, 0], encode)).collect(),
        }
    }
}

/// Encode straight-alpha RGBA8 pixels (row-major, top row first) as a small PNG file in memory.
pub fn encode_rgba(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>, PngError> {
    encode(
        &Pixels {
            width,
            height,
            layout: Layout::Rgba,
            data: rgba.to_vec(),
        },
        Effort::Small,
    )
}

/// Encode `px` as a PNG file in memory with `effort`. RGB pixels keyed on a colour are an RGB
/// PNG with that colour transparent (tRNS): what an RGBA image with alpha 0 exactly there and 255
/// elsewhere decodes to, in three bytes per pixel.
pub fn encode(px: &Pixels, effort: Effort) -> Result<Vec<u8>, PngError> {
    let (color, filter, channels, transparent) = match px.layout {
        Layout::Rgba => (png::ColorType::Rgba, png::Filter::Sub, 4, None),
        Layout::RgbKeyed(key) => (png::ColorType::Rgb, png::Filter::Up, 3, Some(key)),
    };
    check_size(px.width, px.height, px.data.len(), channels)?;
    let mut out = Vec::with_capacity(4096);
    {
        let mut enc = png::Encoder::new(&mut out, px.width, px.height);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_deflate_compression(match effort {
            Effort::Fast => png::DeflateCompression::FdeflateUltraFast,
            Effort::Small => png::DeflateCompression::Level(6),
        });
        enc.set_filter(filter);
        if let Some([r, g, b]) = transparent {
            // tRNS of an 8-bit RGB image: one 16-bit sample per channel.
            enc.set_trns(vec![0, r, 0, g, 0, b]);
        }
        let mut w = enc.write_header()?;
        w.write_image_data(&px.data)?;
        w.finish()?;
    }
    Ok(out)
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
        let px = Pixels {
            width: w,
            height: h,
            layout: Layout::RgbKeyed([0, 0, 0]),
            data: rgb.clone(),
        };
        let want: Vec<u8> = rgb
            .chunks(3)
            .flat_map(|p| match p {
                [0, 0, 0] => [0, 0, 0, 0],
                [r, g, b] => [*r, *g, *b, 255],
                _ => unreachable!(),
            })
            .collect();
        for effort in [Effort::Fast, Effort::Small] {
            let bytes = encode(&px, effort).unwrap();
            let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
            decoder.set_transformations(png::Transformations::EXPAND);
            let mut reader = decoder.read_info().unwrap();
            let mut buf = vec![0; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut buf).unwrap();
            assert_eq!(info.color_type, png::ColorType::Rgba);
            assert_eq!(&buf[..info.buffer_size()], &want[..], "{effort:?}");
        }
    }

    #[test]
    fn the_small_effort_is_smaller_and_decodes_to_the_same_pixels() {
        // A smooth ramp with a transparent disc: the shape of a reachable-height tile.
        let (w, h) = (256u32, 256u32);
        let data: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                let r = ((x - 128.0).powi(2) + (y - 128.0).powi(2)).sqrt();
                if r > 120.0 {
                    [0, 0, 0, 0]
                } else {
                    [(r * 2.0) as u8, (255.0 - r) as u8, (x / 2.0) as u8, 255]
                }
            })
            .collect();
        let px = Pixels {
            width: w,
            height: h,
            layout: Layout::Rgba,
            data: data.clone(),
        };
        let (fast, small) = (
            encode(&px, Effort::Fast).unwrap(),
            encode(&px, Effort::Small).unwrap(),
        );
        assert!(small.len() < fast.len(), "{} {}", small.len(), fast.len());
        for bytes in [fast, small] {
            let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
                .read_info()
                .unwrap();
            let mut buf = vec![0; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut buf).unwrap();
            assert_eq!(&buf[..info.buffer_size()], &data[..]);
        }
    }

    #[test]
    fn wrong_buffer_size_is_an_error() {
        assert!(matches!(
            encode_rgba(2, 2, &[0; 15]),
            Err(PngError::Size { expected: 16, .. })
        ));
        let px = Pixels {
            width: 2,
            height: 2,
            layout: Layout::RgbKeyed([0, 0, 0]),
            data: vec![0; 16],
        };
        assert!(matches!(
            encode(&px, Effort::Fast),
            Err(PngError::Size { expected: 12, .. })
        ));
    }
}
