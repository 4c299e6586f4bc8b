//! Issue 16's grazing sweeps and the capsule's contact area.
//!
//! **Sweeps.** A probe sliding across an edge between two faces gives a force continuous to
//! within the slew limit. The limiter is the server's (`haptic_server::device::limiter`,
//! `LimiterParameters::default().slew_n_per_s` = 5000 N/s): it lets the written force change by
//! at most `slew / rate` per tick, 5 N at 1 kHz and 0.5 N at 10 kHz. A sweep at 0.1 m/s (a slow
//! exploring slide) moves the probe 0.1 mm per tick at 1 kHz and 0.01 mm at 10 kHz; the model's
//! own force must change by no more than the limiter lets through at both rates, so that the
//! limiter never has to cut a step and what the hand feels is the model's force. That bound
//! alone (50 N/mm) would let a small jump through; so the sweep is also run at both spacings
//! and the largest step at 0.01 mm must be at most 0.3 of the largest at 0.1 mm (a force
//! continuous in the pose gives about 0.1; a jump gives 1). Every force and every region's
//! values must be finite at every tick. Paths: across the diagonal between the two triangles of
//! a 12-triangle cube's top face and off its edge (the depth going to zero: grazing), around the
//! edge and down its side, along the top face's diagonal into its corner and off it, across
//! the ridge and the sliver diagonal of a prism of long sliver triangles and off its end; in the
//! `paper` and the `skeleton` tier.
//!
//! **Area.** The capsule's contact area `A_c` is its section by the tangent plane at P (the
//! contact module's docs): checked against the stadium `4 a L + pi a^2` of a capsule lying on a
//! flat face (`a^2 = 2 r d - d^2`, `L` the half length), the sphere's `pi a^2` of a capsule
//! end-on, and a brute-force count of the plane's points within `r` of the core for tilted
//! capsules.

use deform_core::anchors::{AnchorParameters, AnchorSet};
use deform_core::contact::{ContactTracker, Probe, ToolState};
use deform_core::math::{Iso3, Point3, Real, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::model::{BeamSkeletonModel, ModelParameters};
use deform_core::physical::{PhysicalParameters, PhysicalSkeletonModel, Structure};
use deform_core::physics::{Physics, TickOutput};

use super::issue_16_surface_contact::{cuboid, sliver_prism};

/// The server's default slew limit [N/s] (`LimiterParameters::default().slew_n_per_s`).
const SLEW_N_PER_S: Real = 5000.0;
/// The sweep speed [m/s].
const SPEED: Real = 0.1;
const R: Real = 0.010;

fn sphere_at(c: Point3) -> ToolState {
    ToolState {
        world_t_tool: Iso3::translation(c.x, c.y, c.z),
        probe: Probe::Sphere { radius: R },
        velocity: Vec3::zeros(),
    }
}

/// Builds a tier's model over an object.
type Tier = fn(&ElasticObject) -> Box<dyn Physics>;

fn paper(o: &ElasticObject) -> Box<dyn Physics> {
    Box::new(BeamSkeletonModel::new(o.clone(), &ModelParameters::default()).unwrap())
}

fn skeleton(o: &ElasticObject) -> Box<dyn Physics> {
    let anchors = AnchorSet::select(o, &AnchorParameters::default()).unwrap();
    let params = PhysicalParameters {
        youngs_modulus: 3.0e6,
        poisson_ratio: 0.47,
        max_contacts: 2,
        max_tools: 1,
        rebuild_tolerance: 5e-4,
        structure: Structure::Solid,
        calibration: Default::default(),
    };
    Box::new(PhysicalSkeletonModel::new(o.clone(), anchors, params).unwrap())
}

/// A polyline sampled every `step` [m] along its length (its corners kept).
fn sampled(corners: &[Point3], step: Real) -> Vec<Point3> {
    let mut out = vec![corners[0]];
    for w in corners.windows(2) {
        let len = (w[1] - w[0]).norm();
        let n = (len / step).round().max(1.0) as usize;
        for i in 1..=n {
            out.push(w[0] + (w[1] - w[0]) * (i as Real / n as Real));
        }
    }
    out
}

/// Runs a fresh model along `path` (from far away); returns the largest tick-to-tick change of
/// the tool force [N] and the largest force [N]. Asserts every value finite.
fn sweep(name: &str, model: &mut dyn Physics, path: &[Point3]) -> (Real, Real) {
    let mut out = TickOutput::for_physics(model, 1);
    model.step(&[sphere_at(Point3::new(10.0, 10.0, 10.0))], &mut out);
    let (mut last, mut step, mut peak): (Option<Vec3>, Real, Real) = (None, 0.0, 0.0);
    for c in path {
        model.step(&[sphere_at(*c)], &mut out);
        let f = out.tool_forces[0];
        assert!(
            f.iter()
                .chain(out.tool_torques[0].iter())
                .all(|x| x.is_finite()),
            "{name}: force {f:?} at {c:?}"
        );
        for g in &out.regions {
            assert!(
                g.point
                    .iter()
                    .chain(g.normal.iter())
                    .chain(g.force.iter())
                    .all(|x| x.is_finite())
                    && g.depth.is_finite()
                    && g.area.is_finite(),
                "{name}: region {g:?} at {c:?}"
            );
        }
        if let Some(l) = last {
            step = step.max((f - l).norm());
        }
        peak = peak.max(f.norm());
        last = Some(f);
    }
    (step, peak)
}

/// The sweep of `corners` in both tiers at 0.1 and 0.01 mm per tick (module docs).
fn check_sweep(name: &str, o: &ElasticObject, corners: &[Point3]) {
    let tiers: [(&str, Tier); 2] = [("paper", paper), ("skeleton", skeleton)];
    for (tier, make) in tiers {
        let mut steps = [0.0; 2];
        for (k, rate) in [1000.0, 10_000.0].into_iter().enumerate() {
            let path = sampled(corners, SPEED / rate);
            let (step, peak) = sweep(name, &mut *make(o), &path);
            let bound = SLEW_N_PER_S / rate;
            println!("{name}, {tier}, {rate} Hz: largest step {step:.4} N, peak {peak:.3} N");
            assert!(peak > 0.05, "{name}, {tier}: no contact ({peak} N)");
            assert!(
                step <= bound,
                "{name}, {tier}: a step of {step} N at {rate} Hz, above the slew limit's {bound} N"
            );
            steps[k] = step;
        }
        assert!(
            steps[1] <= 0.3 * steps[0] + 1e-6,
            "{name}, {tier}: the largest step does not shrink with the tick's travel \
             ({} N at 0.1 mm, {} N at 0.01 mm): a jump",
            steps[0],
            steps[1]
        );
    }
}

#[test]
fn sliding_across_the_cube_s_top_diagonal_and_off_its_edge_is_continuous() {
    let cube = cuboid(0.1, 0.1, 0.1);
    let z = 0.1 + R - 0.001; // 1 mm deep on the top face
    // the top face's diagonal x = y is crossed at 40 mm; the edge x = 100 mm is passed and the
    // probe grazes off it (the depth falls to zero 1 mm... r past the edge)
    check_sweep(
        "cube: diagonal, then off the edge",
        &cube,
        &[
            Point3::new(0.030, 0.040, z),
            Point3::new(0.1 + 0.006, 0.040, z),
        ],
    );
}

/// The centre on a quarter circle of radius `r - 1 mm` about a line 4 mm inside the edge:
/// 1 mm deep on the top, P over the edge, then 5 mm deep into the side face.
#[test]
fn sliding_around_the_cube_s_edge_and_down_its_side_is_continuous() {
    let cube = cuboid(0.1, 0.1, 0.1);
    let h = R - 0.001;
    let corners: Vec<Point3> = (0..=40)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 * i as Real / 40.0;
            Point3::new(0.1 - 0.004 + h * a.sin(), 0.040, 0.1 + h * a.cos())
        })
        .collect();
    let mut path = vec![Point3::new(0.080, 0.040, 0.1 + h)];
    path.extend(corners);
    check_sweep("cube: around the edge", &cube, &path);
}

#[test]
fn sliding_along_the_cube_s_top_diagonal_into_its_corner_and_off_is_continuous() {
    let cube = cuboid(0.1, 0.1, 0.1);
    let z = 0.1 + R - 0.001;
    // P on the edge between the top face's two triangles all the way, then the corner
    check_sweep(
        "cube: along the diagonal over the corner",
        &cube,
        &[Point3::new(0.060, 0.060, z), Point3::new(0.104, 0.104, z)],
    );
}

#[test]
fn sliding_across_the_sliver_prism_s_ridge_diagonal_and_end_is_continuous() {
    let (length, side) = (0.3, 0.02);
    let prism = sliver_prism(length, side);
    let apex = side * 3f64.sqrt() / 2.0;
    // across the ridge y = side/2 at the top, 1 mm deep on the slanted faces' level
    let z = apex + R - 0.001;
    check_sweep(
        "sliver prism: across the ridge",
        &prism,
        &[
            Point3::new(0.150, 0.002, z - 0.004),
            Point3::new(0.150, 0.010, z),
            Point3::new(0.150, 0.018, z - 0.004),
        ],
    );
    // along the slanted face from (side, 0) to (side/2, apex): its sliver diagonal runs from
    // x = 0 to x = length, crossed at mid-height at x = length/2; then off its end
    let mid = Point3::new(0.0, 0.75 * side, 0.5 * apex);
    let n = Vec3::new(0.0, 0.5 * 3f64.sqrt(), 0.5);
    let c = mid + n * (R - 0.001);
    check_sweep(
        "sliver prism: along a face, across its diagonal, off its end",
        &prism,
        &[
            Point3::new(0.120, c.y, c.z),
            Point3::new(length + 0.006, c.y, c.z),
        ],
    );
}

/// The capsule's section of the plane through P with normal `n`, by counting the points of a
/// grid on the plane within `r` of the core (`cells` per `r`): brute force.
fn counted_section(c0: Point3, c1: Point3, r: Real, p: Point3, n: Vec3, cells: usize) -> Real {
    let e1 = n
        .cross(&Vec3::x())
        .try_normalize(1e-6)
        .unwrap_or_else(|| n.cross(&Vec3::y()).normalize());
    let e2 = n.cross(&e1);
    let h = r / cells as Real;
    let centre = Point3::from((c0.coords + c1.coords) * 0.5);
    let centre = centre - n * (centre - p).dot(&n);
    let extent = ((c1 - c0).norm() + 2.0 * r) * 0.5 + h;
    let m = (extent / h).ceil() as i64;
    // plain arrays: this loop runs millions of times in a debug build
    let v = |x: Vec3| [x.x, x.y, x.z];
    let (o, a, b) = (v(centre - c0), v(e1 * h), v(e2 * h));
    let axis = v(c1 - c0);
    let len2 = axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2];
    let mut count = 0u64;
    for i in -m..=m {
        for j in -m..=m {
            let (fi, fj) = (i as Real, j as Real);
            let x = [0, 1, 2].map(|k| o[k] + a[k] * fi + b[k] * fj);
            let t = ((x[0] * axis[0] + x[1] * axis[1] + x[2] * axis[2]) / len2).clamp(0.0, 1.0);
            let d2: Real = (0..3).map(|k| (x[k] - axis[k] * t).powi(2)).sum();
            if d2 <= r * r {
                count += 1;
            }
        }
    }
    count as Real * h * h
}

fn capsule(c: Point3, axis: Vec3, r: Real, half: Real) -> ToolState {
    // the rotation taking z onto `axis`
    let rot = nalgebra::UnitQuaternion::rotation_between(&Vec3::z(), &axis).unwrap_or_else(|| {
        nalgebra::UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
    });
    ToolState {
        world_t_tool: Iso3::from_parts(c.coords.into(), rot),
        probe: Probe::Capsule {
            radius: r,
            half_length: half,
        },
        velocity: Vec3::zeros(),
    }
}

/// A capsule lying on the cube's flat top, end-on, and tilted: the region's area is the
/// section by the face's plane.
#[test]
fn a_capsule_s_contact_area_is_its_section_by_the_face() {
    let cube = cuboid(0.2, 0.2, 0.1);
    let (r, half) = (0.008, 0.020);
    let top = 0.1;
    for d in [0.5e-3, 1.0e-3, 3.0e-3] {
        let a2 = 2.0 * r * d - d * d;
        let cases = [
            // lying along x: the stadium
            (
                "lying",
                capsule(Point3::new(0.1, 0.1, top + r - d), Vec3::x(), r, half),
                4.0 * a2.sqrt() * half + std::f64::consts::PI * a2,
            ),
            // end-on: the sphere's disc
            (
                "end-on",
                capsule(
                    Point3::new(0.1, 0.1, top + r - d + half),
                    Vec3::z(),
                    r,
                    half,
                ),
                std::f64::consts::PI * a2,
            ),
        ];
        for (name, tool, expected) in cases {
            let mut t = ContactTracker::new(&cube, 4).unwrap();
            let _ = t.update(&cube, &[tool]);
            assert_eq!(t.regions().len(), 1, "{name} at {d}");
            let g = t.regions()[0];
            assert!((g.depth - d).abs() < 1e-9, "{name}: depth {}", g.depth);
            assert!(
                (g.area - expected).abs() < 1e-9 * expected.max(1e-6),
                "{name} at {d} m: area {} for {expected}",
                g.area
            );
        }
    }
    // tilted by 10 to 80 degrees in the xz plane, the lower end 1 mm deep: the area against the
    // counted section of the plane z = top
    for deg in [5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 80.0] {
        let th = Real::to_radians(deg);
        let axis = Vec3::new(th.cos(), 0.0, th.sin());
        let low = Point3::new(0.1, 0.1, top + r - 0.001);
        let c = low + axis * half;
        let tool = capsule(c, axis, r, half);
        let mut t = ContactTracker::new(&cube, 4).unwrap();
        let _ = t.update(&cube, &[tool]);
        assert_eq!(t.regions().len(), 1, "{deg} deg");
        let g = t.regions()[0];
        assert!(g.normal.z > 1.0 - 1e-9);
        let (c0, c1) = tool.probe.core(&tool.world_t_tool);
        let counted = counted_section(c0, c1, r, g.point, Vec3::z(), 100);
        println!(
            "tilted {deg} deg: area {:.4e} m^2, counted {counted:.4e}",
            g.area
        );
        assert!(
            (g.area - counted).abs() < 0.01 * counted,
            "tilted {deg} deg: area {} for the counted {counted}",
            g.area
        );
    }
}
