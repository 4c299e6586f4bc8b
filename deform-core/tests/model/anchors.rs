//! Anchor selection tests (docs/model.md §3.4; 5 + 5 half-shell anchors from the paper's
//! Figs. 5 and 8).

use deform_core::anchors::{
    AnchorKind, AnchorParameters, AnchorSelectError, AnchorSet, DirectionSet, exclusion_radius,
};
use deform_core::math::{Point3, Real, UnitVec3, Vec3};
use deform_core::mesh::generators;
use deform_core::mesh::{ElasticObject, SurfaceKind};

fn shell() -> ElasticObject {
    generators::half_ellipse_shell(&Default::default()).unwrap()
}

fn min_pairwise(set: &AnchorSet, kind: AnchorKind) -> Real {
    let a: Vec<_> = set.as_slice().iter().filter(|a| a.kind == kind).collect();
    let mut m = Real::INFINITY;
    for i in 0..a.len() {
        for j in i + 1..a.len() {
            m = m.min((a[i].position - a[j].position).norm());
        }
    }
    m
}

#[test]
fn half_shell_gets_five_outer_and_five_inner_extremal_anchors() {
    let s = shell();
    let set = AnchorSet::select(&s, &AnchorParameters::half_shell()).unwrap();
    assert_eq!(set.len(), 10);
    assert_eq!((set.outer_count(), set.inner_count()), (5, 5));
    let delta = 0.1 * s.bbox_diagonal();
    assert!(min_pairwise(&set, AnchorKind::Outer) >= delta);
    assert!(min_pairwise(&set, AnchorKind::Inner) >= delta);
    // Fan 0°, 45°, 90°, 135°, 180° in the xz plane; each anchor maximises (x - c)·u over
    // the non-support vertices of its surface, i.e. maximises x·u (c only shifts it).
    for (k, a) in set.as_slice().iter().enumerate() {
        let t = std::f64::consts::PI * (k % 5) as Real / 4.0;
        let u = Vec3::new(t.cos(), 0.0, t.sin());
        let kind = if k < 5 {
            SurfaceKind::Outer
        } else {
            SurfaceKind::Hole
        };
        assert_eq!(s.surface()[a.vertex as usize], kind);
        assert!(!s.support()[a.vertex as usize]);
        let best = s
            .positions()
            .iter()
            .zip(s.surface())
            .zip(s.support())
            .filter(|((_, k2), sup)| **k2 == kind && !**sup)
            .map(|((p, _), _)| p.coords.dot(&u))
            .fold(Real::NEG_INFINITY, Real::max);
        assert!(
            (a.position.coords.dot(&u) - best).abs() < 1e-12,
            "anchor {k}"
        );
        assert_eq!(a.position, s.positions()[a.vertex as usize]);
    }
    // The 90° anchors are the two apices.
    assert!((set.as_slice()[2].position.z - 0.100).abs() < 1e-12);
    assert!((set.as_slice()[7].position.z - 0.090).abs() < 1e-12);
}

#[test]
fn default_anchors_of_a_convex_solid_are_distinct_extremes_off_the_support() {
    let e = generators::ellipsoid(&Default::default()).unwrap();
    let set = AnchorSet::select(&e, &AnchorParameters::default()).unwrap();
    assert_eq!(set.inner_count(), 0);
    assert!(set.len() >= 6 && set.len() <= 14, "{} anchors", set.len());
    assert!(min_pairwise(&set, AnchorKind::Outer) >= 0.1 * e.bbox_diagonal());
    for a in set.as_slice() {
        assert!(!e.support()[a.vertex as usize]);
        assert_eq!(a.kind, AnchorKind::Outer);
    }
    // The six axis extremes are among the anchors (up to the PCA sign).
    let max_x = e
        .positions()
        .iter()
        .map(|p| p.x)
        .fold(Real::NEG_INFINITY, Real::max);
    assert!(
        set.as_slice()
            .iter()
            .any(|a| (a.position.x - max_x).abs() < 1e-12)
    );
}

#[test]
fn dense_direction_sets_are_deduplicated() {
    let r = generators::ring(&Default::default()).unwrap();
    let p = AnchorParameters {
        outer_directions: DirectionSet::Sphere { count: 300 },
        inner_directions: DirectionSet::Sphere { count: 300 },
        ..Default::default()
    };
    let set = AnchorSet::select(&r, &p).unwrap();
    let delta = 0.1 * r.bbox_diagonal();
    assert!(min_pairwise(&set, AnchorKind::Outer) >= delta);
    assert!(min_pairwise(&set, AnchorKind::Inner) >= delta);
    assert!(set.outer_count() < 300 && set.inner_count() > 0);
    let mut v: Vec<u32> = set.as_slice().iter().map(|a| a.vertex).collect();
    v.sort_unstable();
    v.dedup();
    assert_eq!(v.len(), set.len());
}

#[test]
fn many_anchors_can_be_requested_with_a_smaller_dedup_radius() {
    let c = generators::holed_cylinder(&Default::default()).unwrap();
    let set = AnchorSet::select(&c, &AnchorParameters::spread(64, 64, 0.01)).unwrap();
    assert_eq!(set.len(), 128);
}

#[test]
fn impossible_requests_give_typed_errors() {
    let e = generators::ellipsoid(&Default::default()).unwrap();
    let zero = AnchorParameters {
        outer_count: Some(0),
        ..Default::default()
    };
    assert_eq!(
        AnchorSet::select(&e, &zero),
        Err(AnchorSelectError::ZeroAnchors)
    );
    let inner = AnchorParameters {
        inner_count: Some(3),
        ..Default::default()
    };
    assert_eq!(
        AnchorSet::select(&e, &inner),
        Err(AnchorSelectError::InnerOnSolid)
    );
    let many = AnchorParameters {
        outer_count: Some(1_000_000),
        ..Default::default()
    };
    assert!(matches!(
        AnchorSet::select(&e, &many),
        Err(AnchorSelectError::MoreThanVertices {
            kind: AnchorKind::Outer,
            ..
        })
    ));
    let few = AnchorParameters {
        outer_directions: DirectionSet::Fan {
            a: UnitVec3::new_normalize(Vec3::x()),
            b: UnitVec3::new_normalize(Vec3::y()),
            count: 2,
            start: 0.0,
            end: 1.0,
        },
        outer_count: Some(5),
        ..Default::default()
    };
    assert_eq!(
        AnchorSet::select(&e, &few),
        Err(AnchorSelectError::TooFewDistinct {
            kind: AnchorKind::Outer,
            requested: 5,
            found: 2
        })
    );
    let bad = AnchorParameters {
        dedup_fraction: Real::NAN,
        ..Default::default()
    };
    assert!(matches!(
        AnchorSet::select(&e, &bad),
        Err(AnchorSelectError::InvalidParameter { .. })
    ));
    let parallel = AnchorParameters {
        outer_directions: DirectionSet::Fan {
            a: UnitVec3::new_normalize(Vec3::x()),
            b: UnitVec3::new_normalize(Vec3::x()),
            count: 3,
            start: 0.0,
            end: 1.0,
        },
        ..Default::default()
    };
    assert!(matches!(
        AnchorSet::select(&e, &parallel),
        Err(AnchorSelectError::InvalidParameter { .. })
    ));
}

#[test]
fn explicit_anchors_are_validated_and_snapped() {
    let c = generators::holed_cylinder(&Default::default()).unwrap();
    assert_eq!(
        AnchorSet::from_vertices(&c, &[]),
        Err(AnchorSelectError::ZeroAnchors)
    );
    assert_eq!(
        AnchorSet::from_vertices(&c, &[100, 99_999]),
        Err(AnchorSelectError::VertexOutOfRange {
            index: 1,
            vertex: 99_999
        })
    );
    // Vertex 0 is on the bottom ring: support.
    assert_eq!(
        AnchorSet::from_vertices(&c, &[0]),
        Err(AnchorSelectError::SupportVertex {
            index: 0,
            vertex: 0
        })
    );
    assert_eq!(
        AnchorSet::from_vertices(&c, &[100, 200, 100]),
        Err(AnchorSelectError::DuplicateVertex {
            first: 0,
            second: 2,
            vertex: 100
        })
    );
    // Hole vertex first in the list: outer anchors still come first in the set.
    let hole_vertex = (0..c.vertex_count() as u32)
        .find(|&v| c.surface()[v as usize] == SurfaceKind::Hole && !c.support()[v as usize])
        .unwrap();
    let set = AnchorSet::from_vertices(&c, &[hole_vertex, 100]).unwrap();
    assert_eq!(set.as_slice()[0].vertex, 100);
    assert_eq!(set.as_slice()[1].kind, AnchorKind::Inner);
    assert_eq!((set.outer_count(), set.inner_count()), (1, 1));

    // Points: snapped to the nearest vertex; too far is an error.
    let top = Point3::new(0.0401, 0.0, 0.1);
    let set = AnchorSet::from_points(&c, &[top], 1e-3).unwrap();
    assert!((set.as_slice()[0].position - Point3::new(0.040, 0.0, 0.1)).norm() < 1e-12);
    assert!(matches!(
        AnchorSet::from_points(&c, &[Point3::new(0.0, 0.0, 0.05)], 1e-3),
        Err(AnchorSelectError::TooFarFromSurface { index: 0, .. })
    ));
}

#[test]
fn admissible_excludes_anchors_near_the_contact() {
    let s = shell();
    let set = AnchorSet::select(&s, &AnchorParameters::half_shell()).unwrap();
    let apex = Point3::new(0.0, 0.0, 0.100);
    let l_min = exclusion_radius(0.005, s.bbox_diagonal());
    assert_eq!(l_min, 0.1 * s.bbox_diagonal());
    let mut out = Vec::new();
    set.admissible(&apex, l_min, &mut out);
    // The outer apex anchor (distance 0) and the inner apex anchor (10 mm) are excluded.
    assert_eq!(out, vec![0, 1, 3, 4, 5, 6, 8, 9]);
    for &j in &out {
        assert!((set.as_slice()[j].position - apex).norm() >= l_min);
    }
    let mut all = Vec::new();
    set.admissible(&apex, 0.0, &mut all);
    assert_eq!(all.len(), 10);
}
