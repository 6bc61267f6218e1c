//! The legend image of the colour ramp (`GET /v1/tiles/legend.png`): a vertical bar from the
//! lowest stop (bottom) to the altitude cap (top), a tick and an altitude label (metres AMSL) at
//! every stop. Text is drawn with a built-in 5×7 pixel font, so no font file is needed.

use super::colour_ramp::ColourRamp;
use super::png_encode::{encode_rgba, PngError};

/// Legend width, pixels.
pub const WIDTH: u32 = 120;
/// Legend height, pixels.
pub const HEIGHT: u32 = 320;
/// Top and bottom padding of the bar, pixels.
const PAD: u32 = 14;
/// Bar left edge and width, pixels.
const BAR_X: u32 = 10;
const BAR_W: u32 = 26;
/// Glyph scale factor (5×7 font drawn at 2×).
const SCALE: u32 = 2;

/// The characters [`GLYPH_ROWS`] draws, in its order.
const GLYPH_CHARS: &str = "0123456789-m";
/// 5×7 glyphs, one byte per row, bit 4 = leftmost column.
#[rustfmt::skip]
const GLYPH_ROWS: [[u8; 7]; 12] = [
    [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E], [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E], [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F], // 0 1 2
    [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E], [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02], [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E], // 3 4 5
    [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E], [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08], [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E], // 6 7 8
    [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C], [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00], [0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11], // 9 - m
];

/// The glyph of `c`, if the legend draws it.
fn glyph(c: char) -> Option<[u8; 7]> {
    GLYPH_CHARS.find(c).map(|i| GLYPH_ROWS[i])
}

/// An RGBA canvas.
struct Canvas {
    px: Vec<u8>,
}

impl Canvas {
    fn new(fill: [u8; 4]) -> Self {
        Canvas {
            px: fill.repeat((WIDTH * HEIGHT) as usize),
        }
    }

    fn set(&mut self, x: u32, y: u32, c: [u8; 4]) {
        if x < WIDTH && y < HEIGHT {
            let i = ((y * WIDTH + x) * 4) as usize;
            self.px[i..i + 4].copy_from_slice(&c);
        }
    }

    /// Draw `text` with its top-left at `(x, y)`; unknown characters leave a blank cell.
    fn text(&mut self, x: u32, y: u32, text: &str, c: [u8; 4]) {
        for (k, ch) in text.chars().enumerate() {
            let ox = x + k as u32 * 6 * SCALE;
            if let Some(rows) = glyph(ch) {
                for (r, bits) in rows.iter().enumerate() {
                    for col in 0..5u32 {
                        if bits & (0x10 >> col) != 0 {
                            for dy in 0..SCALE {
                                for dx in 0..SCALE {
                                    self.set(ox + col * SCALE + dx, y + r as u32 * SCALE + dy, c);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The canvas row of altitude `alt_m` on the bar (cap at the top, first stop at the bottom).
fn row_of(ramp: &ColourRamp, alt_m: f64) -> u32 {
    let lo = ramp.stops()[0].alt_m;
    let t = (alt_m - lo) / (ramp.cap_alt_m() - lo);
    let span = f64::from(HEIGHT - 2 * PAD);
    (f64::from(HEIGHT - PAD) - t * span).round() as u32
}

/// Render the legend of `ramp` as RGBA pixels (`WIDTH × HEIGHT`, white background).
pub fn legend_rgba(ramp: &ColourRamp) -> Vec<u8> {
    let mut cv = Canvas::new([255, 255, 255, 230]);
    let lo = ramp.stops()[0].alt_m;
    let (top, bottom) = (PAD, HEIGHT - PAD);
    for y in top..=bottom {
        let t = f64::from(bottom - y) / f64::from(bottom - top);
        let mut c = ramp.colour(Some(lo + t * (ramp.cap_alt_m() - lo)));
        c[3] = 255;
        for x in BAR_X..BAR_X + BAR_W {
            cv.set(x, y, c);
        }
    }
    let black = [0, 0, 0, 255];
    let mut label_at = |alt_m: f64| {
        let y = row_of(ramp, alt_m);
        for x in BAR_X + BAR_W..BAR_X + BAR_W + 5 {
            cv.set(x, y, black);
        }
        let label = format!("{}m", alt_m.round() as i64);
        cv.text(BAR_X + BAR_W + 8, y.saturating_sub(7), &label, black);
    };
    for s in ramp.stops() {
        label_at(s.alt_m);
    }
    if ramp
        .stops()
        .iter()
        .all(|s| (s.alt_m - ramp.cap_alt_m()).abs() > 1.0)
    {
        label_at(ramp.cap_alt_m());
    }
    cv.px
}

/// The legend of `ramp` as a PNG file.
pub fn legend_png(ramp: &ColourRamp) -> Result<Vec<u8>, PngError> {
    encode_rgba(WIDTH, HEIGHT, &legend_rgba(ramp))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(px: &[u8], x: u32, y: u32) -> [u8; 4] {
        let i = ((y * WIDTH + x) * 4) as usize;
        [px[i], px[i + 1], px[i + 2], px[i + 3]]
    }

    #[test]
    fn bar_runs_from_the_first_stop_at_the_bottom_to_the_cap_at_the_top() {
        let ramp = ColourRamp::default_ramp();
        let px = legend_rgba(&ramp);
        let mut bottom = ramp.colour(Some(0.0));
        bottom[3] = 255;
        let mut top = ramp.colour(Some(3000.0));
        top[3] = 255;
        assert_eq!(at(&px, BAR_X + 3, HEIGHT - PAD), bottom);
        assert_eq!(at(&px, BAR_X + 3, PAD), top);
    }

    #[test]
    fn every_stop_gets_a_tick_and_dark_label_pixels() {
        let ramp = ColourRamp::default_ramp();
        let px = legend_rgba(&ramp);
        for s in ramp.stops() {
            let y = row_of(&ramp, s.alt_m);
            assert_eq!(at(&px, BAR_X + BAR_W + 2, y), [0, 0, 0, 255]);
            let dark = (BAR_X + BAR_W + 8..WIDTH)
                .flat_map(|x| (y.saturating_sub(7)..y + 7).map(move |yy| (x, yy)))
                .filter(|&(x, yy)| at(&px, x, yy) == [0, 0, 0, 255])
                .count();
            assert!(dark > 20, "label at {} m has {dark} dark pixels", s.alt_m);
        }
        assert!(legend_png(&ramp).unwrap().len() > 100);
    }
}
