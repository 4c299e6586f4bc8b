//! Surface-interpolation tests (docs/model.md §3.9): partition of unity, exactness at
//! anchors, linearity, support, the contact falloff, and input hygiene.

use std::sync::OnceLock;

use deform_core::anchors::{AnchorParameters, AnchorSet};
use deform_core::interp::{
    ContactDistance, ContactInfluence, Falloff, InterpBuildError, InterpParameters,
    SurfaceInterpolator,
};
use deform_core::math::{Point3, Real, Vec3};
use deform_core::mesh::ElasticObject;
use deform_core::mesh::generators;
use proptest::prelude::*;

struct Fixture {
    object: ElasticObject,
    anchors: AnchorSet,
}

fn shell() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let object = generators::half_ellipse_shell(&Default::default()).unwrap();
        let anchors = AnchorSet::select(&object, &AnchorParameters::half_shell()).unwrap();
        Fixture { object, anchors }
    })
}

fn cylinder() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let object = generators::holed_cylinder(&Default::default()).unwrap();
        let anchors = AnchorSet::select(&object, &AnchorParameters::spread(12, 12, 0.05)).unwrap();
        Fixture { object, anchors }
    })
}

fn interp(f: &Fixture, falloff: Falloff, k: usize) -> SurfaceInterpolator {
    SurfaceInterpolator::new(
        &f.object,
        &f.anchors,
        &InterpParameters {
            anchors_per_vertex: k,
            falloff,
            max_contacts: 4,
            ..Default::default()
        },
    )
    .unwrap()
}

fn run(i: &mut SurfaceInterpolator, u: &[Vec3], c: &[ContactInfluence]) -> Vec<Vec3> {
    let mut out = vec![Vec3::repeat(Real::NAN); i.vertex_count()];
    i.apply(u, c, &mut out);
    out
}

fn apex_contact(d: Real) -> ContactInfluence {
    ContactInfluence {
        point: Point3::new(0.0, 0.0, 0.100),
        displacement: Vec3::new(0.0, 0.0, -d),
        radius: 0.005,
    }
}

#[test]
fn weights_are_sparse_nonnegative_and_sum_to_one() {
    for f in [shell(), cylinder()] {
        let i = interp(f, Falloff::Logarithmic, 8);
        assert_eq!(i.anchors_per_vertex(), 8.min(f.anchors.len()));
        assert_eq!(i.unreachable_vertices(), 0);
        for v in 0..i.vertex_count() {
            let (idx, w) = i.weights(v);
            assert_eq!(idx.len(), i.anchors_per_vertex());
            assert!(w.iter().all(|x| *x >= 0.0));
            assert!((w.iter().sum::<Real>() - 1.0).abs() < 1e-12);
            assert!(idx.iter().all(|j| (*j as usize) < f.anchors.len()));
        }
    }
}

#[test]
fn anchor_vertices_get_exactly_their_anchor_displacement() {
    for f in [shell(), cylinder()] {
        let mut i = interp(f, Falloff::Logarithmic, 4);
        let u: Vec<Vec3> = (0..f.anchors.len())
            .map(|j| Vec3::new(j as Real * 1e-3, -(j as Real) * 2e-4, 3e-4))
            .collect();
        let out = run(&mut i, &u, &[]);
        for (j, a) in f.anchors.as_slice().iter().enumerate() {
            assert_eq!(out[a.vertex as usize], u[j], "anchor {j}");
            assert_eq!(i.mean_anchor_distance()[a.vertex as usize], 0.0);
        }
    }
}

#[test]
fn zero_in_gives_zero_out_and_support_stays_fixed() {
    let f = shell();
    let mut i = interp(f, Falloff::Logarithmic, 8);
    let zero = vec![Vec3::zeros(); f.anchors.len()];
    assert!(run(&mut i, &zero, &[]).iter().all(|x| *x == Vec3::zeros()));
    let big = vec![Vec3::new(0.01, 0.02, -0.03); f.anchors.len()];
    let out = run(&mut i, &big, &[apex_contact(0.004)]);
    for (v, s) in f.object.support().iter().enumerate() {
        if *s {
            assert_eq!(out[v], Vec3::zeros());
        } else {
            assert!(out[v] != Vec3::zeros());
        }
    }
}

#[test]
fn the_contact_dent_is_full_inside_the_region_and_vanishes_at_anchors() {
    let f = shell();
    for falloff in [Falloff::Logarithmic, Falloff::Linear] {
        let mut i = interp(f, falloff, 8);
        let zero = vec![Vec3::zeros(); f.anchors.len()];
        let c = apex_contact(0.003);
        let out = run(&mut i, &zero, &[c]);
        // The apex vertex lies inside the contact disc: exactly the contact displacement.
        let apex = f.object.closest_point(&c.point).vertex as usize;
        assert!((out[apex] - c.displacement).norm() < 1e-15);
        // Anchors are unaffected by the contact (w = 0 where ḡ = 0), except the outer apex
        // anchor, which lies inside the contact disc and follows the dent. The inner apex
        // anchor is 10 mm away in space but far along the surface (round the rim): 0.
        for a in f.anchors.as_slice() {
            if a.vertex as usize == apex {
                assert_eq!(out[a.vertex as usize], c.displacement);
            } else {
                assert_eq!(out[a.vertex as usize], Vec3::zeros());
            }
        }
        // The dent decays with distance from the apex along the outer surface: w in [0, 1].
        for (v, o) in out.iter().enumerate() {
            let w = -o.z / 0.003;
            assert!((-1e-12..=1.0 + 1e-12).contains(&w), "vertex {v}: w = {w}");
            assert!(o.x.abs() < 1e-18 && o.y.abs() < 1e-18);
        }
    }
}

#[test]
fn log_falloff_decays_faster_near_the_contact_than_the_linear_ratio() {
    let f = shell();
    let mut log = interp(f, Falloff::Logarithmic, 8);
    let mut lin = interp(f, Falloff::Linear, 8);
    assert_eq!(log.falloff(), Falloff::Logarithmic);
    let zero = vec![Vec3::zeros(); f.anchors.len()];
    let c = apex_contact(0.003);
    let a = run(&mut log, &zero, &[c]);
    let b = run(&mut lin, &zero, &[c]);
    // A vertex ~15 mm from the apex on the outer surface, outside the 5 mm contact disc.
    let near = f
        .object
        .positions()
        .iter()
        .enumerate()
        .filter(|(v, _)| f.object.surface()[*v] == deform_core::mesh::SurfaceKind::Outer)
        .min_by(|x, y| {
            let dx = ((x.1 - c.point).norm() - 0.015).abs();
            let dy = ((y.1 - c.point).norm() - 0.015).abs();
            dx.total_cmp(&dy)
        })
        .unwrap()
        .0;
    let (wl, wn) = (-a[near].z, -b[near].z);
    assert!(wl > 0.0 && wn > 0.0);
    assert!(
        wl < wn,
        "log {wl} should be below linear {wn} near the contact"
    );
}

#[test]
fn geodesic_contact_distance_respects_the_wall_and_euclidean_does_not() {
    let f = shell();
    let make = |contact_distance| {
        SurfaceInterpolator::new(
            &f.object,
            &f.anchors,
            &InterpParameters {
                contact_distance,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let mut geo = make(ContactDistance::Geodesic);
    let mut euc = make(ContactDistance::Euclidean);
    assert_eq!(euc.contact_distance(), ContactDistance::Euclidean);
    let zero = vec![Vec3::zeros(); f.anchors.len()];
    // Off-apex contact at 45° so that no anchor sits under it.
    let p = f.object.closest_point(&Point3::new(0.08, 0.08, 0.09));
    let c = ContactInfluence {
        point: p.point,
        displacement: -p.normal.into_inner() * 0.003,
        radius: 0.005,
    };
    let a = run(&mut geo, &zero, &[c]);
    let b = run(&mut euc, &zero, &[c]);
    // The inner-surface vertex right under the contact (10 mm through the wall).
    let under = f
        .object
        .positions()
        .iter()
        .enumerate()
        .filter(|(v, _)| f.object.surface()[*v] == deform_core::mesh::SurfaceKind::Hole)
        .min_by(|x, y| (x.1 - c.point).norm().total_cmp(&(y.1 - c.point).norm()))
        .unwrap()
        .0;
    // Geodesically it is ~300 mm away (round the rim); in space 10 mm.
    assert!(
        a[under].norm() < 0.2 * b[under].norm(),
        "{} vs {}",
        a[under].norm(),
        b[under].norm()
    );
    // Both are full inside the contact disc.
    assert!((a[p.vertex as usize] - c.displacement).norm() < 1e-15);
    assert!((b[p.vertex as usize] - c.displacement).norm() < 1e-15);
}

#[test]
fn overlapping_contacts_never_exceed_full_weight() {
    let f = shell();
    let mut i = interp(f, Falloff::Logarithmic, 8);
    let zero = vec![Vec3::zeros(); f.anchors.len()];
    let c = apex_contact(0.002);
    let out = run(&mut i, &zero, &[c, c, c]);
    for o in &out {
        assert!(o.norm() <= 0.002 * (1.0 + 1e-12));
    }
    let apex = f.object.closest_point(&c.point).vertex as usize;
    assert!((out[apex] - c.displacement).norm() < 1e-15);
}

#[test]
fn non_finite_and_mismatched_inputs_are_contained() {
    let f = cylinder();
    let mut i = interp(f, Falloff::Logarithmic, 8);
    let mut u = vec![Vec3::new(0.001, 0.0, 0.0); f.anchors.len()];
    u[0] = Vec3::new(Real::NAN, 0.0, 0.0);
    let bad = ContactInfluence {
        point: Point3::new(Real::INFINITY, 0.0, 0.0),
        displacement: Vec3::zeros(),
        radius: 0.01,
    };
    let out = run(&mut i, &u, &[bad]);
    assert!(out.iter().all(|o| o.iter().all(|x| x.is_finite())));
    // Short anchor slice (missing = 0) and a short output buffer: no panic.
    let mut short = vec![Vec3::zeros(); 10];
    i.apply(&u[..2], &[], &mut short);
    assert!(short.iter().all(|o| o.iter().all(|x| x.is_finite())));
}

#[test]
fn construction_errors_are_typed() {
    let f = shell();
    let zero_k = SurfaceInterpolator::new(
        &f.object,
        &f.anchors,
        &InterpParameters {
            anchors_per_vertex: 0,
            ..Default::default()
        },
    );
    assert_eq!(zero_k.unwrap_err(), InterpBuildError::ZeroAnchorsPerVertex);
    // Anchors of a bigger mesh on a smaller object.
    let small = generators::ring(&Default::default()).unwrap();
    let far = AnchorSet::from_vertices(&f.object, &[2700]).unwrap();
    let err = SurfaceInterpolator::new(&small, &far, &InterpParameters::default()).unwrap_err();
    assert_eq!(
        err,
        InterpBuildError::AnchorOutOfRange {
            anchor: 0,
            vertex: 2700
        }
    );
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (-0.01..0.01f64, -0.01..0.01f64, -0.01..0.01f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Partition of unity: equal anchor displacements (and an equal contact displacement)
    /// move every free vertex by exactly that amount.
    #[test]
    fn weights_sum_to_one(d in vec3(), k in 1usize..10, px in -0.05..0.05f64, log in any::<bool>()) {
        let f = cylinder();
        let falloff = if log { Falloff::Logarithmic } else { Falloff::Linear };
        let mut i = interp(f, falloff, k);
        let u = vec![d; f.anchors.len()];
        let c = ContactInfluence { point: Point3::new(0.040, px, 0.06), displacement: d, radius: 0.006 };
        for contacts in [&[][..], &[c][..]] {
            let out = run(&mut i, &u, contacts);
            for (v, o) in out.iter().enumerate() {
                let expected = if f.object.support()[v] { Vec3::zeros() } else { d };
                prop_assert!((o - expected).norm() <= 1e-14, "vertex {}: {:?} vs {:?}", v, o, expected);
            }
        }
    }

    /// Linearity in the anchor displacements (no contact), and joint linearity in the anchor
    /// and contact displacements for a fixed contact geometry.
    #[test]
    fn interpolation_is_linear(
        u1 in proptest::collection::vec(vec3(), 24),
        u2 in proptest::collection::vec(vec3(), 24),
        c1 in vec3(), c2 in vec3(),
        alpha in -2.0..2.0f64, beta in -2.0..2.0f64,
    ) {
        let f = cylinder();
        prop_assume!(f.anchors.len() == 24);
        let mut i = interp(f, Falloff::Logarithmic, 6);
        let mix: Vec<Vec3> = u1.iter().zip(&u2).map(|(a, b)| a * alpha + b * beta).collect();
        let contact = |d: Vec3| ContactInfluence { point: Point3::new(-0.040, 0.0, 0.05), displacement: d, radius: 0.005 };
        for with_contact in [false, true] {
            let cs = |d: Vec3| if with_contact { vec![contact(d)] } else { vec![] };
            let a = run(&mut i, &u1, &cs(c1));
            let b = run(&mut i, &u2, &cs(c2));
            let m = run(&mut i, &mix, &cs(c1 * alpha + c2 * beta));
            for v in 0..m.len() {
                let lin = a[v] * alpha + b[v] * beta;
                prop_assert!((m[v] - lin).norm() <= 1e-15, "vertex {}", v);
            }
        }
    }
}
