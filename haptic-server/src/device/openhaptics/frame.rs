//! From the HD frame to the driver's device frame, and the device's numbers.
//!
//! ```text
//! HD frame      x right, y up, z towards the user; millimetres; origin where the device's
//!               calibration puts it (not the workspace centre)
//! device frame  x right, y away from the user, z up; metres; origin = the centre of the
//!               usable workspace (HD_USABLE_WORKSPACE_DIMENSIONS) - what the server's
//!               world_T_device maps onto the scene (z-up)
//!
//!   p_dev = R (p_hd - c) / 1000       c = usable-workspace centre [mm]
//!   v_dev = R v_hd / 1000             R_dev = R R_hd      f_hd = R^T f_dev   [N]
//!   R = rotation of +90 deg about x:  x_hd -> x,  y_hd (up) -> z,  z_hd (towards user) -> -y
//! ```
//!
//! So pushing the stylus down (-y in HD) moves the tool down in the scene (-z), and a force
//! pushing the tool up (+z) pushes the stylus up (+y in HD).
use crate::math::{Real, Vec3};
use nalgebra::{Matrix3, UnitQuaternion};

/// Millimetres per metre: HD positions are in mm.
pub const MM_PER_M: Real = 1000.0;

/// The HD-to-device-frame rotation `R` for an HD device model.
///
/// Every HD device (PHANTOM Premium 1.0/1.5/3.0 and 6DOF, Omni, Desktop, Touch, Touch X)
/// reports in the same y-up, z-towards-the-user frame, so every model gets the rotation of
/// +90° about x; a model is looked up (not assumed) so a device with another convention is a
/// one-line addition here. A scene or caller can still override it
/// ([`OpenHapticsParameters::frame_r_hd`](super::OpenHapticsParameters::frame_r_hd)).
pub fn frame_r_hd_for_model(model: &str) -> UnitQuaternion<Real> {
    // every HD model known (above) uses the HD convention; the model is the key for a device
    // that does not
    let _ = model;
    y_up_to_z_up()
}

/// The rotation a scene's `[device] axes` asks for: `y_up` the HD frame turned to z up
/// ([`y_up_to_z_up`]), `z_up` none.
pub fn axes_rotation(axes: deform_core::scene::DeviceAxes) -> UnitQuaternion<Real> {
    match axes {
        deform_core::scene::DeviceAxes::YUp => y_up_to_z_up(),
        deform_core::scene::DeviceAxes::ZUp => UnitQuaternion::identity(),
    }
}

/// The rotation of +90° about x: HD's y-up frame to a z-up frame.
pub fn y_up_to_z_up() -> UnitQuaternion<Real> {
    UnitQuaternion::from_matrix(&Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, 0.0, -1.0, //
        0.0, 1.0, 0.0,
    ))
}

/// The mapping from the HD frame to the device frame (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HdFrame {
    /// `R`: device frame from HD frame.
    pub frame_r_hd: UnitQuaternion<Real>,
    /// `c`: the usable-workspace centre in the HD frame \[mm\].
    pub centre_hd_mm: Vec3,
}

impl Default for HdFrame {
    fn default() -> Self {
        Self {
            frame_r_hd: y_up_to_z_up(),
            centre_hd_mm: Vec3::zeros(),
        }
    }
}

impl HdFrame {
    /// A position \[mm\] in the HD frame -> the device frame \[m\].
    pub fn position(&self, p_hd_mm: &Vec3) -> Vec3 {
        self.frame_r_hd * (p_hd_mm - self.centre_hd_mm) / MM_PER_M
    }

    /// A velocity \[mm/s\] in the HD frame -> the device frame \[m/s\].
    pub fn velocity(&self, v_hd_mm_s: &Vec3) -> Vec3 {
        self.frame_r_hd * v_hd_mm_s / MM_PER_M
    }

    /// A stylus rotation in the HD frame -> the device frame.
    pub fn rotation(&self, r_hd: &UnitQuaternion<Real>) -> UnitQuaternion<Real> {
        self.frame_r_hd * r_hd
    }

    /// A force \[N\] in the device frame -> the HD frame.
    pub fn force_to_hd(&self, f: &Vec3) -> Vec3 {
        self.frame_r_hd.inverse() * f
    }
}

/// The centre of an HD workspace box (min x, y, z, max x, y, z) \[mm\].
pub fn box_centre_mm(b: &[f64; 6]) -> Vec3 {
    Vec3::new(
        0.5 * (b[0] + b[3]),
        0.5 * (b[1] + b[4]),
        0.5 * (b[2] + b[5]),
    )
}

/// The largest distance \[mm\] from `centre` to a corner of the box `b`.
pub fn box_reach_mm(b: &[f64; 6], centre: &Vec3) -> Real {
    let mut r: Real = 0.0;
    for &x in &[b[0], b[3]] {
        for &y in &[b[1], b[4]] {
            for &z in &[b[2], b[5]] {
                r = r.max((Vec3::new(x, y, z) - centre).norm());
            }
        }
    }
    r
}

/// Whether a workspace box is usable: finite, each max above its min.
pub fn box_is_valid(b: &[f64; 6]) -> bool {
    b.iter().all(|x| x.is_finite()) && b[3] > b[0] && b[4] > b[1] && b[5] > b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pushing_the_stylus_down_in_hd_is_down_in_the_device_frame() {
        let f = HdFrame {
            frame_r_hd: frame_r_hd_for_model("Touch"),
            centre_hd_mm: Vec3::new(0.0, 10.0, -35.0),
        };
        // the centre maps to the origin
        assert!(f.position(&Vec3::new(0.0, 10.0, -35.0)).norm() < 1e-15);
        // 20 mm down (HD -y) -> 0.02 m down (-z)
        let p = f.position(&Vec3::new(0.0, -10.0, -35.0));
        assert!((p - Vec3::new(0.0, 0.0, -0.02)).norm() < 1e-12, "{p:?}");
        // towards the user (HD +z) -> -y (the scene's y points away from the user)
        let q = f.position(&Vec3::new(0.0, 10.0, -25.0));
        assert!((q - Vec3::new(0.0, -0.01, 0.0)).norm() < 1e-12, "{q:?}");
        // x stays x
        let r = f.position(&Vec3::new(5.0, 10.0, -35.0));
        assert!((r - Vec3::new(0.005, 0.0, 0.0)).norm() < 1e-12);
        // an upward force in the scene pushes the stylus up in HD
        let up = f.force_to_hd(&Vec3::new(0.0, 0.0, 2.0));
        assert!((up - Vec3::new(0.0, 2.0, 0.0)).norm() < 1e-12, "{up:?}");
    }

    /// A scene's `[device] axes`: `y_up` is the HD frame turned to z up (HD -y is the scene's
    /// down), `z_up` leaves the device's axes alone.
    #[test]
    fn the_scenes_axes_choose_the_rotation() {
        use deform_core::scene::DeviceAxes;
        let down_hd = Vec3::new(0.0, -1.0, 0.0);
        assert!(
            (axes_rotation(DeviceAxes::YUp) * down_hd - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12
        );
        assert_eq!(axes_rotation(DeviceAxes::ZUp) * down_hd, down_hd);
    }

    #[test]
    fn workspace_box_centre_and_reach() {
        let b = [-80.0, -50.0, -70.0, 80.0, 70.0, 0.0];
        let c = box_centre_mm(&b);
        assert_eq!(c, Vec3::new(0.0, 10.0, -35.0));
        assert!(
            (box_reach_mm(&b, &c) - (80.0f64 * 80.0 + 60.0 * 60.0 + 35.0 * 35.0).sqrt()).abs()
                < 1e-9
        );
        assert!(box_is_valid(&b));
        assert!(!box_is_valid(&[0.0, 0.0, 0.0, 0.0, 1.0, 1.0]));
    }
}
