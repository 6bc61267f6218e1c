//! `reachmap footprint --format png`: the paper's Fig 14 view — the heading-fan footprint and the
//! four flown paths (000, R90, L90, R180) for the paper model and the corrected model side by
//! side on one chart, east/north metres from the aircraft. Drawn with plotters; the label font
//! is a TrueType file found on the system (`REACHMAP_FONT`, else DejaVu Sans from Debian's
//! `fonts-dejavu-core`).

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

use super::flight_args::FlightArgs;
use super::CliError;
use crate::flight::manoeuvre::descent::DescentError;
use crate::flight::manoeuvre::glide::Hold;
use crate::flight::manoeuvre::turn::Side;
use crate::flight::numeric::stop::NeverStop;
use crate::flight::reach::footprint::heading_fan;
use crate::flight::Vec2;
use crate::situation::{Model, Situation};

/// Environment variable naming a TrueType font for the labels.
pub const FONT_ENV: &str = "REACHMAP_FONT";
/// Fonts tried when `REACHMAP_FONT` is not set.
const FONT_CANDIDATES: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];
/// Picture size (pixels).
const SIZE: (u32, u32) = (1200, 1100);
/// Points drawn along each turn.
const TURN_POINTS: u32 = 48;

/// Register the label font once per process. plotters keeps fonts for the whole process
/// (`&'static` bytes), so the file's bytes are leaked deliberately, once.
fn register_font() -> Result<(), CliError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let path = std::env::var(FONT_ENV).ok().or_else(|| {
            FONT_CANDIDATES
                .iter()
                .find(|p| Path::new(p).is_file())
                .map(|p| p.to_string())
        });
        let path = path.ok_or_else(|| {
            format!("no TrueType font found: set {FONT_ENV} or install fonts-dejavu-core")
        })?;
        let bytes = std::fs::read(&path).map_err(|e| format!("cannot read font {path}: {e}"))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{path} is not a usable TrueType font"))
    })
    .clone()
    .map_err(|e| CliError::Other(anyhow::anyhow!(e)))
}

/// One model's drawing: footprint ring and the four paths.
struct Drawing {
    label: &'static str,
    colour: RGBColor,
    ring: Vec<(f64, f64)>,
    paths: Vec<(&'static str, Vec<(f64, f64)>)>,
}

fn xy(p: Vec2) -> (f64, f64) {
    (p.x, p.y)
}

/// A flown path: the turn sampled along its angle, the exit speed change, then the straight
/// glide to the floor (sampled at eight intermediate altitudes, so drift in a wind profile shows).
fn flown_path(
    flight: &Situation,
    floor_m: f64,
    turn_rad: f64,
) -> Result<Vec<(f64, f64)>, DescentError> {
    let d = &flight.descent;
    let s = d.delay(flight.start, flight.delay_s, floor_m)?;
    let side = Side::of_turn(turn_rad);
    let path = d.turn_path(s, side)?;
    let mut pts = vec![xy(flight.start.position)];
    for k in 0..=TURN_POINTS {
        let t = path.at(turn_rad.abs() * f64::from(k) / f64::from(TURN_POINTS))?;
        pts.push(xy(t.state.position));
    }
    let t = path.at(turn_rad.abs())?;
    let end = d.roll_out(
        &t,
        d.motion(Hold::Heading(t.state.heading_rad), t.state.alt_m)?
            .v_eas_mps,
    );
    for k in 1..=8 {
        let to = end.alt_m - (end.alt_m - floor_m) * f64::from(k) / 8.0;
        let g = d.glide(Hold::Heading(end.heading_rad), end.alt_m, to)?;
        pts.push(xy(end.position + g.ground));
    }
    Ok(pts)
}

fn drawing(args: &FlightArgs, model: Model, floor_m: f64) -> Result<Drawing, CliError> {
    let mut a = args.clone();
    a.aircraft.model = model;
    if model == Model::Paper {
        // The paper model has no energy ledger, hence no start airspeed.
        a.eas_mps = None;
    }
    let flight = a.validate()?;
    let other = |e: DescentError| CliError::Other(e.into());
    let fan = heading_fan(
        &flight.descent,
        flight.start,
        flight.delay_s,
        floor_m,
        2f64.to_radians(),
        &NeverStop,
    )
    .map_err(|e| CliError::Other(e.into()))?;
    let mut paths = Vec::new();
    for (name, turn) in [
        ("000", 0.0),
        ("R90", FRAC_PI_2),
        ("L90", -FRAC_PI_2),
        ("R180", PI),
    ] {
        paths.push((name, flown_path(&flight, floor_m, turn).map_err(other)?));
    }
    let (label, colour) = match model {
        Model::Paper => ("paper (σ ≡ 1, EAS, V_io)", RGBColor(30, 90, 200)),
        Model::Corrected => (
            "corrected (ISA TAS, speed to fly, energy)",
            RGBColor(210, 40, 40),
        ),
    };
    Ok(Drawing {
        label,
        colour,
        ring: fan.iter().map(|s| xy(s.end)).collect(),
        paths,
    })
}

/// Draw the Fig 14 picture for these flags to `out`.
pub fn draw(
    args: &FlightArgs,
    flight: &Situation,
    floor_m: f64,
    out: &Path,
) -> Result<(), CliError> {
    register_font()?;
    let drawings = [
        drawing(args, Model::Paper, floor_m)?,
        drawing(args, Model::Corrected, floor_m)?,
    ];
    let all = drawings
        .iter()
        .flat_map(|d| d.ring.iter().chain(d.paths.iter().flat_map(|p| p.1.iter())));
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    // Equal scales on both axes, 8 % padding.
    let span = (x1 - x0).max(y1 - y0) * 1.08;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (xr, yr) = (
        cx - span / 2.0..cx + span / 2.0,
        cy - span / 2.0..cy + span / 2.0,
    );
    let plot_err = |e: String| CliError::Other(anyhow::anyhow!("drawing {}: {e}", out.display()));
    let root = BitMapBackend::new(out, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(e.to_string()))?;
    let wind = args
        .wind
        .as_deref()
        .map_or_else(|| "no wind".to_string(), |w| format!("wind {w}"));
    let title = format!(
        "{}: heading-fan footprint at {:.1} m AMSL from {:.0} m, heading {:.0}°, bank {:.0}°, {wind}",
        flight.aircraft.id,
        floor_m,
        flight.start.alt_m,
        flight.start.heading_rad.to_degrees(),
        flight.descent.turn_model.bank_rad.to_degrees()
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)
        .map_err(|e| plot_err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("east (m)")
        .y_desc("north (m)")
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(|e| plot_err(e.to_string()))?;
    for d in &drawings {
        let mut ring = d.ring.clone();
        if let Some(first) = ring.first().copied() {
            ring.push(first);
        }
        let colour = d.colour;
        chart
            .draw_series(LineSeries::new(ring, colour.stroke_width(3)))
            .map_err(|e| plot_err(e.to_string()))?
            .label(format!("{} footprint and paths", d.label))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 30, y)], colour.stroke_width(3))
            });
        for (name, pts) in &d.paths {
            chart
                .draw_series(LineSeries::new(
                    pts.clone(),
                    colour.mix(0.6).stroke_width(1),
                ))
                .map_err(|e| plot_err(e.to_string()))?;
            if let Some(&end) = pts.last() {
                chart
                    .draw_series([Circle::new(end, 4, colour.filled())])
                    .map_err(|e| plot_err(e.to_string()))?;
                chart
                    .draw_series([Text::new(
                        name.to_string(),
                        (end.0 + span * 0.01, end.1 + span * 0.01),
                        ("sans-serif", 18).into_font().color(&colour),
                    )])
                    .map_err(|e| plot_err(e.to_string()))?;
            }
        }
    }
    chart
        .draw_series([Circle::new((0.0, 0.0), 6, BLACK.filled())])
        .map_err(|e| plot_err(e.to_string()))?
        .label("aircraft (engine failure)")
        .legend(|(x, y)| Circle::new((x + 15, y), 5, BLACK.filled()));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| plot_err(e.to_string()))?;
    root.present().map_err(|e| plot_err(e.to_string()))?;
    Ok(())
}
