//! Contact regions across the wire: the model's [`RegionReport`] to the wire's
//! [`ContactRegion`] (servo thread, allocation-free), and a wire region back to the dent the
//! surface interpolation draws ([`ContactInfluence::dent`], the same formula the model uses).
//!
//! Frames and units are unchanged across the bridge: world frame, \[m\], \[m^2\], \[N\]; `force`
//! is the force ON the object (the tool feels its opposite).
use deform_core::interp::ContactInfluence;
use deform_core::math::{Point3, UnitVec3, Vec3};
use deform_core::model::RegionReport;
use deform_core::physical::FieldLoad;
use shm_protocol::ContactRegion;

/// The wire form of one region. Allocation-free.
#[must_use]
pub fn to_wire(r: &RegionReport) -> ContactRegion {
    ContactRegion {
        id: r.id,
        tool: r.tool,
        rebuilt: u8::from(r.rebuilt),
        reserved: 0,
        point: [r.point.x, r.point.y, r.point.z],
        normal: [r.normal.x, r.normal.y, r.normal.z],
        depth: r.depth,
        area: r.area,
        radius: r.radius,
        force: [r.force.x, r.force.y, r.force.z],
    }
}

/// The dent a wire region draws on the surface (the same as [`RegionReport::influence`]).
#[must_use]
pub fn influence(c: &ContactRegion) -> ContactInfluence {
    ContactInfluence::dent(
        Point3::from(c.point),
        Vec3::from(c.normal),
        c.depth,
        c.radius,
    )
}

/// The load a wire region puts on the `skeleton` tier's surface field (the same as
/// [`RegionReport::field_load`]); a non-unit normal is normalised, and a zero or non-finite one
/// becomes NaN, which the field skips.
#[must_use]
pub fn field_load(c: &ContactRegion) -> FieldLoad {
    FieldLoad {
        point: Point3::from(c.point),
        normal: crate::snapshot::unit(c.normal)
            .unwrap_or_else(|| UnitVec3::new_unchecked(Vec3::repeat(f64::NAN))),
        depth: c.depth,
        radius: c.radius,
        force: Vec3::from(c.force),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_region_draws_the_same_dent_on_both_sides_of_the_wire() {
        let r = RegionReport {
            id: 7,
            tool: 1,
            point: Point3::new(0.01, -0.02, 0.14),
            normal: UnitVec3::new_normalize(Vec3::new(0.1, 0.2, 1.0)),
            depth: 4e-4,
            area: 3e-6,
            radius: 1e-3,
            force: Vec3::new(0.5, -0.25, -6.0),
            rebuilt: true,
        };
        let w = to_wire(&r);
        assert_eq!((w.id, w.tool, w.rebuilt), (7, 1, 1));
        assert_eq!(w.force, [0.5, -0.25, -6.0]);
        assert_eq!(influence(&w), r.influence());
        assert_eq!(field_load(&w), r.field_load());
    }
}
