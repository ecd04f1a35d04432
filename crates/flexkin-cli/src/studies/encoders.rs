//! Real encoders on the headline run: each link's tip slope quantised at the options'
//! resolutions, rate and acceleration from the Savitzky–Golay differentiator (7 samples, order 4,
//! lag 3); compared with the truth now (what a controller gets), at the filter's time stamp (the
//! differentiator's accuracy alone), and with the ideal-input estimate (the encoder's own share).

use std::fmt::Write;

use flexkin::encoder::{Encoder, EncoderChannel, SavitzkyGolay};

use crate::plan::{Options, PAPER, Run, headline_run};
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{DifferentiatorSettings, EncoderRow, Part};
use flexkin_eval::evaluation::{
    LinkErrors, LinkSeries, StudyError, TcpErrors, delta_series, kinematics_for, link_errors,
    motor_angles, tcp_errors, tcp_from_deflections, worst,
};

/// The differentiator's window, order and lag (samples).
const WINDOW: usize = 7;
const ORDER: usize = 4;
const LAG: usize = 3;

/// The real-encoder study.
pub struct EncoderStudy;

impl Study for EncoderStudy {
    fn name(&self) -> &'static str {
        "encoders"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, true)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        evaluate(ctx).unwrap_or_else(|e| StudyOutput::failed("encoder study", e))
    }
}

/// Errors with a quantised encoder (`counts` per revolution at `sample_rate`) on the tip slope
/// and the differentiator: (real time, aligned, the differentiator's delay in s, the quantised
/// deflection `g · angle(counts)` at every sample).
fn encoder_errors(
    series: &LinkSeries,
    gain: f64,
    counts: u64,
    sample_rate: f64,
) -> Result<(LinkErrors, LinkErrors, f64, Vec<f64>), StudyError> {
    let e = |x: flexkin::encoder::EncoderError| StudyError(format!("encoder {counts}: {x}"));
    let mut enc = Encoder::new(counts, sample_rate).map_err(e)?;
    let sg = SavitzkyGolay::<WINDOW>::for_encoder(&enc, ORDER, LAG).map_err(e)?;
    let mut ch = EncoderChannel::new(sg).map_err(e)?;
    let (lag, first) = (ch.lag(), ch.warm_up());
    let n = series.slope[0].len();
    if n <= first {
        return Err(StudyError(
            "record shorter than the differentiator window".into(),
        ));
    }
    let mut est = [Vec::new(), Vec::new(), Vec::new()];
    let mut quantised = Vec::with_capacity(n);
    for &theta in &series.slope[0] {
        let c = enc.read(theta).map_err(e)?;
        quantised.push(gain * enc.angle(c));
        if let Some(s) = ch.push(c).map_err(e)? {
            est[0].push(gain * s.angle);
            est[1].push(gain * s.derivatives.rate);
            est[2].push(gain * s.derivatives.acceleration);
        }
    }
    let truth_rt: [Vec<f64>; 3] = series.deflection.clone().map(|v| v[first..].to_vec());
    let real_time = link_errors(&est, &truth_rt)?;
    // Aligned: rate/acc refer to sample k − lag; the position is undelayed.
    let m = est[1].len();
    let aligned_truth = [
        truth_rt[0].clone(),
        series.deflection[1][first - lag..first - lag + m].to_vec(),
        series.deflection[2][first - lag..first - lag + m].to_vec(),
    ];
    let aligned = link_errors(&est, &aligned_truth)?;
    Ok((real_time, aligned, ch.delay(), quantised))
}

fn evaluate(ctx: &Context<'_>) -> Result<StudyOutput, StudyError> {
    let rec = ctx.record(PAPER)?;
    let cfg = ctx.headline_config(true);
    let headline = ctx.headline()?;
    let mut s = StudyOutput::default();
    let report = &mut s.report;
    let _ = writeln!(
        report,
        "\nReal encoders on the same run: tip slope quantised, rate and acceleration from the Savitzky–Golay differentiator \
         ({WINDOW} samples, order {ORDER}, {LAG}-sample lag) at {} Hz; 'real time' = vs the truth now, 'aligned' = vs the truth at the filter's time stamp:",
        cfg.sample_rate
    );
    let _ = writeln!(
        report,
        "  {:<31} {:>9} {:>9} {:>9}   {:>9}",
        "counts/rev, compared with", "defl %", "vel %", "acc %", "TCP %"
    );
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let motors = motor_angles(rec)?;
    let series = delta_series(rec)?;
    let mut rows = Vec::new();
    'counts: for &counts in &ctx.opts.encoder_counts {
        let (mut rt, mut al, mut quantised, mut delay) = (vec![], vec![], vec![], 0.0);
        for l in &series {
            match encoder_errors(l, headline.gain, counts, cfg.sample_rate) {
                Ok((a, b, d, q)) => {
                    rt.push(a);
                    al.push(b);
                    quantised.push(q);
                    delay = d;
                }
                Err(e) => {
                    s.failures.push(format!("encoder {counts}: {e}"));
                    continue 'counts;
                }
            }
        }
        let q3 = [0, 1, 2].map(|i| quantised[i].clone());
        let tcp: TcpErrors = tcp_errors(&tcp_from_deflections(&kin, &motors, &q3)?, rec)?.into();
        // The encoder's own share: the same pipeline against the ideal-input estimate g·(θ, θ̇, θ̈).
        let mut vs_ideal = Vec::new();
        for (l, est) in series.iter().zip(&headline.estimates) {
            let as_truth = LinkSeries {
                slope: l.slope.clone(),
                deflection: est.clone(),
            };
            vs_ideal.push(encoder_errors(&as_truth, headline.gain, counts, cfg.sample_rate)?.1);
        }
        for (label, v) in [
            ("vs truth, real time", &rt),
            ("vs truth, aligned", &al),
            ("vs ideal input, aligned", &vs_ideal),
        ] {
            let _ = writeln!(
                report,
                "  2^{:<3.0} {:<26} {:>9.3} {:>9.3} {:>9.3}   {:>9.4}",
                (counts as f64).log2(),
                label,
                100.0 * worst(v, |l| l.tip_deflection.relative_error),
                100.0 * worst(v, |l| l.tip_deflection_rate.relative_error),
                100.0 * worst(v, |l| l.tip_deflection_acc.relative_error),
                100.0 * tcp.max_relative()
            );
        }
        rows.push(EncoderRow {
            counts_per_rev: counts,
            differentiator: DifferentiatorSettings {
                kind: "savitzky-golay".into(),
                window: WINDOW,
                order: ORDER,
                lag: LAG,
                delay_s: delay,
            },
            real_time: rt,
            aligned: al,
            encoder_share_aligned: vs_ideal,
            tcp,
        });
    }
    s.parts.push(Part::Encoders(rows));
    Ok(s)
}
