//! Offscreen pictures without a GPU: a flat-shaded painter's-algorithm rasteriser drawn
//! through plotters' bitmap backend, and line plots of forces against time.
use std::path::Path;

use anyhow::{Context, Result};
use deform_core::math::{Point3, Real, Vec3};
use plotters::prelude::*;

/// A projected triangle: mean depth, screen corners, shaded colour.
type Face = (Real, [(i32, i32); 3], RGBColor);

/// Camera direction: azimuth about +z and elevation above the xy plane [degrees].
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Azimuth [deg].
    pub azimuth_deg: Real,
    /// Elevation [deg].
    pub elevation_deg: Real,
}

/// Renders a triangle mesh to a PNG, each triangle coloured by `values` (mean of its vertices,
/// scaled to `[0, vmax]`) and shaded by a fixed light.
pub fn mesh_png(
    path: &Path,
    positions: &[Point3],
    triangles: &[[u32; 3]],
    values: &[Real],
    vmax: Real,
    title: &str,
    view: View,
) -> Result<()> {
    let (w, h) = (900u32, 760u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let (az, el) = (
        view.azimuth_deg.to_radians(),
        view.elevation_deg.to_radians(),
    );
    // View basis: `fwd` points from the camera into the scene.
    let fwd = -Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let right = fwd.cross(&Vec3::z()).normalize();
    let up = right.cross(&fwd);
    let n = positions.len().max(1) as Real;
    let c = positions.iter().fold(Vec3::zeros(), |s, p| s + p.coords) / n;
    let radius = positions
        .iter()
        .map(|p| (p.coords - c).norm())
        .fold(0.0, Real::max)
        .max(1e-12);
    let scale = 0.42 * (h.min(w) as Real) / radius;
    let (cx, cy) = (w as Real / 2.0, h as Real / 2.0 + 20.0);
    let project = |p: &Point3| {
        let d = p.coords - c;
        (
            (cx + scale * d.dot(&right)) as i32,
            (cy - scale * d.dot(&up)) as i32,
            d.dot(&fwd),
        )
    };
    let light = (-fwd + 0.5 * up + 0.3 * right).normalize();
    let mut faces: Vec<Face> = Vec::with_capacity(triangles.len());
    for t in triangles {
        let [a, b, cc] = t.map(|i| positions[i as usize]);
        let normal = (b - a).cross(&(cc - a));
        let len = normal.norm();
        if len == 0.0 || normal.dot(&fwd) >= 0.0 {
            continue; // degenerate or facing away
        }
        let shade = 0.3 + 0.7 * (normal / len).dot(&light).max(0.0);
        let value = t.iter().map(|&i| values[i as usize]).sum::<Real>() / 3.0;
        let s = if vmax > 0.0 {
            (value / vmax).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let base = ViridisRGB::get_color(s);
        let col = RGBColor(
            (base.0 as Real * shade) as u8,
            (base.1 as Real * shade) as u8,
            (base.2 as Real * shade) as u8,
        );
        let (pa, pb, pc) = (project(&a), project(&b), project(&cc));
        let depth = (pa.2 + pb.2 + pc.2) / 3.0;
        faces.push((depth, [(pa.0, pa.1), (pb.0, pb.1), (pc.0, pc.1)], col));
    }
    // Painter's algorithm: far faces first.
    faces.sort_by(|x, y| y.0.total_cmp(&x.0));
    for (_, pts, col) in &faces {
        root.draw(&Polygon::new(pts.to_vec(), col.filled()))?;
    }
    root.draw(&Text::new(
        title.to_string(),
        (20, 16),
        ("sans-serif", 22).into_font(),
    ))?;
    // Colour bar: 0 .. vmax.
    let (bx, by, bw, bh) = (w as i32 - 60, 80, 22, 300);
    for k in 0..bh {
        let s = 1.0 - k as Real / bh as Real;
        root.draw(&Rectangle::new(
            [(bx, by + k), (bx + bw, by + k + 1)],
            ViridisRGB::get_color(s).filled(),
        ))?;
    }
    for (s, label) in [(1.0, vmax), (0.0, 0.0)] {
        let y = by + ((1.0 - s) * bh as Real) as i32;
        root.draw(&Text::new(
            format!("{:.2} mm", label * 1e3),
            (bx - 70, y - 6),
            ("sans-serif", 14).into_font(),
        ))?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// A line plot of several series against time.
pub fn lines_png(
    path: &Path,
    title: &str,
    y_label: &str,
    time: &[Real],
    series: &[(String, Vec<Real>)],
) -> Result<()> {
    let root = BitMapBackend::new(path, (1000, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    // non-finite values never size an axis (plotters would not end laying out its ticks)
    let t_max = time
        .iter()
        .copied()
        .filter(|t| t.is_finite())
        .fold(0.0, Real::max)
        .max(1e-9);
    let y_max = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, Real::max)
        .max(1e-9)
        * 1.08;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..t_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(y_label)
        .draw()?;
    for (k, (name, v)) in series.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                time.iter().copied().zip(v.iter().copied()),
                colour.stroke_width(2),
            ))?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
