//! The report's shared table rows: per-link errors against the paper's claims, the TCP per axis,
//! and the reference's description.

use std::fmt::Write;

use flexkin_sim::{DeltaBackend, DeltaConfig};

use flexkin_eval::evaluation::{LinkErrors, TcpErrors};
use flexkin_eval::metrics::SeriesError;

/// `x` (a fraction) as a percentage with three decimals.
pub fn pct(x: f64) -> String {
    format!("{:.3} %", 100.0 * x)
}

/// Rows of per-link deflection / velocity / acceleration errors beside the paper's claims.
pub fn link_rows(out: &mut String, label: &str, links: &[LinkErrors]) {
    for (i, l) in links.iter().enumerate() {
        let rows: [(&str, &SeriesError, &str, &str); 3] = [
            ("tip deflection", &l.tip_deflection, "m", "< 2 % (< 1e-4 m)"),
            (
                "  velocity",
                &l.tip_deflection_rate,
                "m/s",
                "< 6 % (3e-3 m/s)",
            ),
            (
                "  acceleration",
                &l.tip_deflection_acc,
                "m/s²",
                "< 13 % (0.2 m/s²)",
            ),
        ];
        for (name, e, unit, paper) in rows {
            let _ = writeln!(
                out,
                "  {label:<10} link {}  {name:<16} {:>11.3e} {unit:<5} of {:>9.3e}  {:>10}   paper {paper}",
                i + 1,
                e.max_abs_error,
                e.max_abs_truth,
                pct(e.relative_error)
            );
        }
    }
}

/// Rows of TCP errors per axis beside the paper's claims.
pub fn tcp_rows(out: &mut String, label: &str, t: &TcpErrors) {
    let paper = ["0.03 % (1e-4 m)", "0.02 % (5e-5 m)", "0.007 % (1.5e-5 m)"];
    for (k, (axis, e)) in t.axes().iter().enumerate() {
        let _ = writeln!(
            out,
            "  {label:<10} TCP {axis}         {:>11.3e} m     of range {:>7.4} m  {:>10}   paper {}",
            e.max_abs_error,
            e.range,
            pct(e.relative_error),
            paper[k]
        );
    }
}

/// `x / y / z` TCP errors in one line: absolute (m) and relative (%).
pub fn tcp_line(t: &TcpErrors) -> String {
    t.axes()
        .iter()
        .map(|(_, e)| {
            format!(
                "{:.3e} m ({:.3} %)",
                e.max_abs_error,
                100.0 * e.relative_error
            )
        })
        .collect::<Vec<_>>()
        .join(" / ")
}

/// One line describing the reference run of `cfg`.
pub fn describe_reference(cfg: &DeltaConfig) -> String {
    if cfg.backend == DeltaBackend::Reduced {
        return format!(
            "reference: flexkin-sim reduced-order flexible Delta ({} modes per link, loop closed exactly, RK4 at dt = {:e} s; \
             not the rapier reference), damping ζ1 = {}, gravity {}, {} s, sample rate {} Hz",
            cfg.reduced_modes,
            cfg.reduced_dt,
            cfg.damping_ratio,
            if cfg.gravity { "on" } else { "off" },
            cfg.duration,
            cfg.sample_rate
        );
    }
    let h = cfg.dt / cfg.substeps as f64;
    let omega1 = cfg.link.clamped_free_omega(0);
    format!(
        "reference: flexkin-sim flexible Delta (rapier multibodies), N = {} segments per link, dt = {:e} s × {} substeps, \
         damping ζ1 = {} (+ numerical ≈ {:.4} at f1), gravity {}, {} s, sample rate {} Hz",
        cfg.segments,
        cfg.dt,
        cfg.substeps,
        cfg.damping_ratio,
        omega1 * h / 2.0,
        if cfg.gravity { "on" } else { "off" },
        cfg.duration,
        cfg.sample_rate
    )
}
