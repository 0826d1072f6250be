//! `hoverplan plot`: a PNG figure of a plan, drawn from its controls re-simulated at 1 ms (what
//! the vehicle flies), with fonts embedded so no system package is needed.

use crate::args::PlotArgs;
use hoverplan::model::{hover_state, State};
use hoverplan::verify::{dense_rollout, PlanFile};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::process::ExitCode;

static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

type Panel<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// A piecewise-constant command drawn as steps: its corner points, label and colour.
type Steps<'a> = (Vec<(f64, f64)>, &'a str, RGBAColor);

pub fn run(args: PlotArgs) -> anyhow::Result<ExitCode> {
    let plan = PlanFile::load(&args.plan)?;
    super::verify::check_output(&plan, &args.plan, args.scenario.as_deref(), &args.out)?;
    let w = super::verify::world(&plan, &args.plan, args.scenario.as_deref())?;
    let ps = &plan.scenario;
    let h = ps.final_time / ps.horizon_steps as f64;
    let y0 = hover_state(&w.vehicle, w.start, 0.0);
    let states = dense_rollout(&w.vehicle, &y0, &plan.controls, h);
    let dt = h / ((states.len() - 1) / plan.controls.len()) as f64;
    // Every 10th millisecond is plenty for a 1600-pixel figure.
    let samples: Vec<(f64, State)> = states.iter().enumerate().step_by(10).map(|(i, s)| (i as f64 * dt, *s)).collect();
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    // The figure is drawn into memory, encoded, then written to --out like every output.
    let mut rgb = vec![0u8; 3 * (SIZE.0 * SIZE.1) as usize];
    let result = draw(&mut rgb, &plan, &w, &samples, h)
        .and_then(|()| encode_png(&rgb, SIZE))
        .and_then(|bytes| Ok(hoverplan::atomic::write_atomic(&args.out, &bytes)?));
    match result {
        Ok(()) => {
            if !hoverplan::atomic::is_stdout(&args.out) {
                crate::say!("wrote {}", args.out.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Err(anyhow::anyhow!("cannot write {}: {e}", args.out.display())),
    }
}

/// The figure's size in pixels.
const SIZE: (u32, u32) = (1600, 1500);

/// An 8-bit RGB PNG of `rgb` (rows top to bottom).
fn encode_png(rgb: &[u8], (width, height): (u32, u32)) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

fn draw(rgb: &mut [u8], plan: &PlanFile, w: &super::verify::World, s: &[(f64, State)], h: f64) -> anyhow::Result<()> {
    let root = BitMapBackend::with_buffer(rgb, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "{} — {} ({} intervals, tf = {} s)",
        plan.scenario.name, plan.status, plan.scenario.horizon_steps, plan.scenario.final_time
    );
    let root = root.titled(&title, ("sans-serif", 28))?;
    let panels = root.split_evenly((3, 2));
    let tf = plan.scenario.final_time;
    let steps = |k: usize| -> Vec<(f64, f64)> {
        plan.controls.iter().enumerate().flat_map(|(i, u)| [(i as f64 * h, u[k]), ((i + 1) as f64 * h, u[k])]).collect()
    };
    let tilt = w.vehicle.tilt_max;
    time_panel(&panels[0], "position", "m", tf, s, &[(0, "x", RED), (1, "y", BLUE), (2, "z", GREEN)], &[], &[])?;
    time_panel(&panels[1], "velocity", "m/s", tf, s, &[(3, "vx", RED), (4, "vy", BLUE), (5, "vz", GREEN)], &[], &[])?;
    time_panel(
        &panels[2],
        "attitude (commands as steps)",
        "rad",
        tf,
        s,
        &[(6, "theta", RED), (7, "phi", BLUE)],
        &[(steps(0), "u_theta", RED.mix(0.4)), (steps(1), "u_phi", BLUE.mix(0.4))],
        &[-tilt, tilt],
    )?;
    time_panel(
        &panels[3],
        "thrust (command as steps)",
        "N",
        tf,
        s,
        &[(9, "T", RED)],
        &[(steps(2), "u_T", RED.mix(0.4))],
        &[0.0, w.vehicle.thrust_max],
    )?;
    map_panel(&panels[4], "top view (x–y)", w, s, (0, 1))?;
    map_panel(&panels[5], "side view (x–z)", w, s, (0, 2))?;
    root.present()?;
    Ok(())
}

/// Curves of state components against time, optional step series and dashed bounds.
fn time_panel(
    area: &Panel,
    title: &str,
    unit: &str,
    tf: f64,
    s: &[(f64, State)],
    curves: &[(usize, &str, RGBColor)],
    steps: &[Steps],
    bounds: &[f64],
) -> anyhow::Result<()> {
    let values = curves
        .iter()
        .flat_map(|(k, _, _)| s.iter().map(move |(_, y)| y[*k]))
        .chain(steps.iter().flat_map(|(v, _, _)| v.iter().map(|p| p.1)))
        .chain(bounds.iter().copied());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..tf, (lo - pad)..(hi + pad))?;
    chart.configure_mesh().x_desc("t (s)").y_desc(unit).label_style(("sans-serif", 14)).draw()?;
    for &(k, label, color) in curves {
        chart
            .draw_series(LineSeries::new(s.iter().map(|(t, y)| (*t, y[k])), color.stroke_width(2)))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
    }
    for (pts, label, color) in steps {
        let c = *color;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c));
    }
    for &b in bounds {
        chart.draw_series(DashedLineSeries::new([(0.0, b), (tf, b)], 8, 6, BLACK.mix(0.6).stroke_width(1)))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// A projection of the mesh's triangle edges with the flown path and the start and goal.
fn map_panel(
    area: &Panel,
    title: &str,
    w: &super::verify::World,
    s: &[(f64, State)],
    (a, b): (usize, usize),
) -> anyhow::Result<()> {
    let st = w.env.stats();
    let (lo, hi) = (st.bounds_min, st.bounds_max);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo[a]..hi[a], lo[b]..hi[b])?;
    let axis = ["x (m)", "y (m)", "z (m)"];
    chart.configure_mesh().x_desc(axis[a]).y_desc(axis[b]).label_style(("sans-serif", 14)).draw()?;
    // Surfaces seen edge-on (walls in the top view) carry the footprint; faces turned toward
    // the viewer (floor, ceiling) would only cover it with their tessellation.
    let c = 3 - a - b;
    let gray = RGBColor(120, 120, 120).mix(0.5);
    chart.draw_series(
        w.env
            .triangles()
            .filter(|t| {
                let n = (t[1] - t[0]).cross(t[2] - t[0]);
                n[c].abs() < 0.7 * n.length()
            })
            .map(|t| {
                let p = |k: usize| (t[k][a], t[k][b]);
                PathElement::new(vec![p(0), p(1), p(2), p(0)], gray)
            }),
    )?;
    chart.draw_series(LineSeries::new(s.iter().map(|(_, y)| (y[a], y[b])), BLUE.stroke_width(2)))?;
    chart.draw_series([
        Circle::new((w.start[a], w.start[b]), 6, GREEN.filled()),
        Circle::new((w.goal[a], w.goal[b]), 6, RED.filled()),
    ])?;
    Ok(())
}
