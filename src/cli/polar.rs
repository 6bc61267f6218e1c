//! `reachmap polar fit`: identify a measured polar from noisy `(v_eas_mps, sink_mps)` samples
//! (flight-log CSV) with [`fit_polar`] and print an aircraft profile TOML that is itself a valid
//! `--aircraft` file: the clean measured points, the least-squares parabola and its rms beside
//! them as comments, and with `--turn-samples` the per-bank turn-sink correction
//! ([`fit_turn_sink`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::{numeric_csv, CliError};
use crate::flight::aero::polar::SpeedLimits;
use crate::flight::aero::polar_fit::{fit_polar, PolarFitOptions};
use crate::flight::aero::turn_sink::MAX_BANK_RAD;
use crate::flight::aero::turn_sink_fit::{fit_turn_sink, TurnSample};

/// Flags of `reachmap polar`.
#[derive(Debug, Clone, Args)]
pub struct PolarArgs {
    /// The polar subcommand.
    #[command(subcommand)]
    pub command: PolarCommand,
}

/// The polar subcommands.
#[derive(Debug, Clone, Subcommand)]
pub enum PolarCommand {
    /// Fit a measured polar to samples and print a profile TOML.
    Fit(FitArgs),
}

/// Flags of `reachmap polar fit`.
#[derive(Debug, Clone, Args)]
pub struct FitArgs {
    /// CSV with columns v_eas_mps,sink_mps (one steady-glide sample a line).
    #[arg(long)]
    pub samples: PathBuf,
    /// Aircraft weight the samples were flown at (N, > 0); recorded in the profile.
    #[arg(long, allow_hyphen_values = true)]
    pub weight_n: f64,
    /// Profile id and name (default: the samples file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// CSV with columns bank_deg,v_eas_mps,sink_mps from steady banked glides (at least two
    /// banks): fits a factor on the turn-sink rule per bank and speed flown, stored in the profile
    /// (method §14.17).
    #[arg(long)]
    pub turn_samples: Option<PathBuf>,
}

/// Run `reachmap polar ...`.
pub fn run(args: &PolarArgs) -> Result<(), CliError> {
    match &args.command {
        PolarCommand::Fit(f) => {
            print!("{}", fit(f)?);
            Ok(())
        }
    }
}

fn read_samples(path: &Path) -> Result<Vec<(f64, f64)>, CliError> {
    let rows = numeric_csv::read("--samples", path, &["v_eas_mps", "sink_mps"])?;
    rows.iter()
        .map(|row| {
            let positive = |i: usize| row.num(i).filter(|v| *v > 0.0);
            match (row.fields.len(), positive(0), positive(1)) {
                (2, Some(v), Some(s)) => Ok((v, s)),
                _ => Err(CliError::usage(format!(
                    "--samples {} line {}: expected two finite positive numbers v_eas_mps,sink_mps",
                    path.display(),
                    row.line
                ))),
            }
        })
        .collect()
}

fn read_turn_samples(path: &Path) -> Result<Vec<TurnSample>, CliError> {
    let rows = numeric_csv::read(
        "--turn-samples",
        path,
        &["bank_deg", "v_eas_mps", "sink_mps"],
    )?;
    rows.iter()
        .map(|row| {
            let bad = |what: &str| {
                CliError::usage(format!(
                    "--turn-samples {} line {}: {what}",
                    path.display(),
                    row.line
                ))
            };
            let (bank, v, sink) = match (row.fields.len(), row.num(0), row.num(1), row.num(2)) {
                (3, Some(b), Some(v), Some(s)) => (b, v, s),
                _ => return Err(bad("expected three finite numbers bank_deg,v_eas_mps,sink_mps")),
            };
            if !(bank > 0.0 && bank <= MAX_BANK_RAD.to_degrees()) {
                return Err(bad(&format!("bank_deg {bank} is outside the allowed range (0, 75]")));
            }
            if v.is_nan() || v <= 0.0 {
                return Err(bad(&format!("v_eas_mps {v} is outside the allowed range (0, ∞)")));
            }
            if sink.is_nan() || sink <= 0.0 {
                return Err(bad(&format!("sink_mps {sink} is outside the allowed range (0, ∞) (sink is positive descending)")));
            }
            Ok(TurnSample {
                bank_rad: bank.to_radians(),
                v_eas_mps: v,
                sink_mps: sink,
            })
        })
        .collect()
}

/// The profile TOML for `args`.
pub fn fit(args: &FitArgs) -> Result<String, CliError> {
    if !(args.weight_n.is_finite() && args.weight_n > 0.0) {
        return Err(CliError::usage(format!(
            "--weight-n {} is outside the allowed range (0, ∞) N",
            args.weight_n
        )));
    }
    let samples = read_samples(&args.samples)?;
    let result = fit_polar(&samples, &PolarFitOptions::default())
        .map_err(|e| CliError::usage(format!("--samples: {e}")))?;
    let name = match &args.name {
        Some(n) => n.clone(),
        None => args
            .samples
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("fitted")
            .to_string(),
    };
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(CliError::usage(format!(
            "--name `{name}` must be letters, digits, '-' or '_'"
        )));
    }
    // The model never leaves the identified speed range: its ends are the limits.
    let (v_lo, v_hi) = match (result.points.first(), result.points.last()) {
        (Some(lo), Some(hi)) => (lo.0, hi.0),
        _ => return Err(CliError::usage("--samples: no points identified")),
    };
    let limits = SpeedLimits {
        stall_eas_mps: v_lo,
        never_exceed_eas_mps: v_hi,
    };
    let polar = result
        .polar(limits)
        .map_err(|e| CliError::usage(format!("--samples: identified polar rejected: {e}")))?;
    let turn = match &args.turn_samples {
        None => None,
        Some(path) => {
            let samples = read_turn_samples(path)?;
            let fit = fit_turn_sink(&polar, &samples)
                .map_err(|e| CliError::usage(format!("--turn-samples: {e}")))?;
            Some((path.display().to_string(), samples.len(), fit))
        }
    };
    let best = polar.best_glide();
    let p = &result.parabola;
    let src = args.samples.display();
    let mut t = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(t, "id = \"{name}\"");
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(
        t,
        "source = \"reachmap polar fit of {src}: {} samples kept, {} rejected as outliers, at weight {} N\"",
        result.samples_used, result.samples_rejected, args.weight_n
    );
    let _ = writeln!(t);
    let _ = writeln!(
        t,
        "# Least-squares parabola of the kept samples, Vs = a V^3 + b / V (docs/method.md §2):"
    );
    let _ = writeln!(
        t,
        "#   a = {:.6e}, b = {:.4}, rms = {:.4} m/s",
        p.a, p.b, p.rms_mps
    );
    let _ = writeln!(
        t,
        "# Robust sample scatter about the measured curve: {:.4} m/s.",
        result.noise_mps
    );
    let _ = writeln!(
        t,
        "# Best glide of the measured polar: {:.2} m/s EAS, L/D {:.2}. Weight {} N.",
        best.v_eas_mps, best.glide_ratio, args.weight_n
    );
    let _ = writeln!(t, "[polar]");
    let _ = writeln!(t, "points = [");
    for (v, s) in &result.points {
        let _ = writeln!(t, "  [{v:.4}, {s:.4}],");
    }
    let _ = writeln!(t, "]");
    let _ = writeln!(t);
    let _ = writeln!(t, "[limits]");
    let _ = writeln!(t, "stall_eas_mps = {v_lo:.4}");
    let _ = writeln!(t, "never_exceed_eas_mps = {v_hi:.4}");
    let _ = writeln!(t);
    let _ = writeln!(t, "[turn]");
    let _ = writeln!(t, "default_bank_deg = 45.0");
    let _ = writeln!(t, "max_bank_deg = 60.0");
    let _ = writeln!(t);
    if let Some((turn_src, n, fit)) = &turn {
        let _ = writeln!(
            t,
            "# Turn sink against the rule n^(3/2) Vs(V/sqrt(n)) (docs/method.md §14.17), per bank:"
        );
        for b in &fit.banks {
            let factors = b
                .factor
                .points
                .iter()
                .map(|(v, k)| format!("{k:.4} at {v:.2} m/s"))
                .collect::<Vec<_>>()
                .join(", ");
            let _ = writeln!(
                t,
                "#   {:.1} deg: {} samples, factor {factors}, rms {:.4} m/s",
                b.factor.bank_rad.to_degrees(),
                b.samples,
                b.rms_mps
            );
        }
        // One entry per bank and speed, at the speed's mean EAS (method §14.17, eq 102); the
        // speeds are written when any bank has more than one.
        let sloped = fit.banks.iter().any(|b| b.factor.points.len() > 1);
        let entries: Vec<(f64, f64, f64)> = fit
            .banks
            .iter()
            .flat_map(|b| {
                let bank = b.factor.bank_rad.to_degrees();
                b.factor.points.iter().map(move |&(v, k)| (bank, v, k))
            })
            .collect();
        let list = |f: &dyn Fn(&(f64, f64, f64)) -> String| {
            entries.iter().map(f).collect::<Vec<_>>().join(", ")
        };
        let _ = writeln!(t, "[turn_sink]");
        let _ = writeln!(t, "banks_deg = [{}]", list(&|e| format!("{:.4}", e.0)));
        if sloped {
            let _ = writeln!(t, "speeds_eas_mps = [{}]", list(&|e| format!("{:.4}", e.1)));
        }
        let _ = writeln!(t, "factors = [{}]", list(&|e| format!("{:.6}", e.2)));
        let _ = writeln!(
            t,
            "source = \"reachmap polar fit --turn-samples {turn_src}: {n} steady banked glides at {} banks\"",
            fit.banks.len()
        );
        let _ = writeln!(t);
    }
    let _ = writeln!(t, "[citations]");
    let _ = writeln!(t, "points = \"identified from {src} by reachmap polar fit (binning, LOESS, convex projection, MAD outlier rejection)\"");
    let _ = writeln!(t, "stall_eas_mps = \"lowest identified speed, so the model never flies below the data; replace with the type's stall speed\"");
    let _ = writeln!(t, "never_exceed_eas_mps = \"highest identified speed, so the model never flies above the data\"");
    let _ = writeln!(t, "default_bank_deg = \"docs/method.md §5/§14.4: 45 deg minimises height loss per heading change at constant CL\"");
    let _ = writeln!(
        t,
        "max_bank_deg = \"14 CFR 91.307(c): normal-category limit without parachutes\""
    );
    Ok(t)
}
