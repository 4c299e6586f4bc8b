//! From a validated [`Scene`] to the things that run: the elastic object, the model's and the
//! interpolator's parameters, the tools, and a headless run that plays the scripted motions.
use std::path::Path;

use super::types::*;
use crate::anchors::{AnchorParameters, AnchorSelectError, AnchorSet, DirectionSet};
use crate::contact::{Probe, ToolState};
use crate::force::ForceLawKind;
use crate::interp::{Falloff, InterpBuildError, InterpParameters, SurfaceInterpolator};
use crate::math::{Iso3, Point3, Real, UnitVec3, Vec3};
use crate::mesh::generators::{
    self, EllipsoidParameters, GenerateError, HalfShellParameters, HoledCylinderParameters,
    RingParameters,
};
use crate::mesh::io::{self, MeshLoadError};
use crate::mesh::{ElasticObject, ObjectBuildError, SurfaceKind};
use crate::model::{AnchorChoice, BeamSkeletonModel, ModelBuildError, ModelParameters};
use crate::physical::{
    Calibration, PhysicalBuildError, PhysicalParameters, PhysicalSkeletonModel, RingGeometry,
    Structure, TubeGeometry,
};
use crate::physics::{Physics, TickOutput};
use crate::pipeline::{EffectCoefficients, ServoPipeline};
use crate::precomputed::{
    PrecomputedBuildError, PrecomputedModel, PrecomputedParameters, ResponseTables,
};
use crate::skeleton::{AnchorRule, SkeletonParameters};
use crate::surface::TierSurface;
use crate::tiers::SceneModel;

/// Why a valid scene could not be turned into a running model.
#[derive(Debug, thiserror::Error)]
pub enum SceneBuildError {
    /// The object generator refused its dimensions. Fix: see the message.
    #[error("object: {0}")]
    Generate(#[from] GenerateError),
    /// The mesh file could not be loaded. Fix: see the message.
    #[error("object mesh: {0}")]
    MeshLoad(#[from] MeshLoadError),
    /// The loaded mesh and its tags do not form a valid object. Fix: see the message.
    #[error("object: {0}")]
    Object(#[from] ObjectBuildError),
    /// The model could not be built (anchors, skeleton parameters). Fix: see the message.
    #[error("model: {0}")]
    Model(#[from] ModelBuildError),
    /// The interpolation weights could not be built. Fix: see the message.
    #[error("interpolation: {0}")]
    Interp(#[from] InterpBuildError),
    /// The anchors could not be selected. Fix: see the message.
    #[error("anchors: {0}")]
    Anchors(#[from] AnchorSelectError),
    /// The skeleton tier could not be built. Fix: see the message.
    #[error("skeleton tier: {0}")]
    Physical(#[from] PhysicalBuildError),
    /// The precomputed tier could not be built from its tables. Fix: see the message.
    #[error("precomputed tier: {0}")]
    Precomputed(#[from] PrecomputedBuildError),
    /// The scene asks for the precomputed tier but no response tables were given. Fix: build it
    /// where the finite-element precomputation runs (`haptic-server`, `deform`: they compute
    /// and cache the tables), or pass the tables (`HeadlessRun::with_tables`).
    #[error(
        "[model] kind = \"precomputed\" needs the response tables of the finite-element precomputation; run it through haptic-server or deform, which compute and cache them"
    )]
    NeedsTables,
}

impl Scene {
    /// Builds the elastic object: the generator with the scene's dimensions, or the mesh file
    /// (relative paths resolved against `base_dir`, normally the scene file's folder).
    ///
    /// Mesh files: every vertex is `Outer` unless `has_hole`, in which case vertices whose
    /// normal points towards the mesh's vertical axis (through the centroid) are `Hole`
    /// [our choice]; support = vertices within `support.bottom_height_m` of the lowest point.
    ///
    /// # Errors
    /// [`SceneBuildError`] when the generator, the file or the object validation fails.
    pub fn build_object(&self, base_dir: &Path) -> Result<ElasticObject, SceneBuildError> {
        let h = self.support.bottom_height_m;
        Ok(match &self.object {
            ObjectSpec::Ring {
                major_radius_m,
                tube_radius_m,
            } => generators::ring(&RingParameters {
                major_radius: *major_radius_m,
                tube_radius: *tube_radius_m,
                support_height: h,
                ..RingParameters::default()
            })?,
            ObjectSpec::HalfEllipseShell {
                semi_axis_xy_m,
                semi_axis_z_m,
                wall_m,
            } => generators::half_ellipse_shell(&HalfShellParameters {
                outer_semi_axis_xy: *semi_axis_xy_m,
                outer_semi_axis_z: *semi_axis_z_m,
                wall: *wall_m,
                ..HalfShellParameters::default()
            })?,
            ObjectSpec::HoledCylinder {
                outer_radius_m,
                inner_radius_m,
                height_m,
            } => generators::holed_cylinder(&HoledCylinderParameters {
                outer_radius: *outer_radius_m,
                inner_radius: *inner_radius_m,
                height: *height_m,
                ..HoledCylinderParameters::default()
            })?,
            ObjectSpec::Ellipsoid { semi_axes_m } => generators::ellipsoid(&EllipsoidParameters {
                semi_axis_x: semi_axes_m[0],
                semi_axis_y: semi_axes_m[1],
                semi_axis_z: semi_axes_m[2],
                support_height: h,
                ..EllipsoidParameters::default()
            })?,
            ObjectSpec::Mesh { path, has_hole } => {
                let full = base_dir.join(path);
                let mesh = if path.to_ascii_lowercase().ends_with(".stl") {
                    io::load_stl(&full)?
                } else {
                    io::load_obj(&full)?
                };
                let pos = mesh.positions();
                let n = pos.len().max(1) as Real;
                let centroid = pos.iter().fold(Vec3::zeros(), |s, p| s + p.coords) / n;
                let zmin = pos.iter().map(|p| p.z).fold(Real::INFINITY, Real::min);
                let support: Vec<bool> = pos.iter().map(|p| p.z <= zmin + h).collect();
                // Area-weighted vertex normals, only to tag the hole side.
                let mut normals = vec![Vec3::zeros(); pos.len()];
                for t in mesh.triangles() {
                    let [a, b, c] = t.map(|i| pos[i as usize]);
                    let nrm = (b - a).cross(&(c - a));
                    for &i in t {
                        normals[i as usize] += nrm;
                    }
                }
                let surface = pos
                    .iter()
                    .zip(&normals)
                    .map(|(p, nrm)| {
                        let radial = Vec3::new(p.x - centroid.x, p.y - centroid.y, 0.0);
                        if *has_hole && nrm.dot(&radial) < 0.0 {
                            SurfaceKind::Hole
                        } else {
                            SurfaceKind::Outer
                        }
                    })
                    .collect();
                ElasticObject::new("mesh", mesh, surface, support)?
            }
        })
    }

    /// The model's parameters for `object` (explicit anchor points are snapped to the nearest
    /// vertex of `object`).
    pub fn model_parameters(&self, object: &ElasticObject) -> ModelParameters {
        let anchors = match (&self.anchors.points, &self.object) {
            (Some(points), _) => AnchorChoice::Explicit(
                points
                    .iter()
                    .map(|p| nearest_vertex(object, &Point3::new(p[0], p[1], p[2])))
                    .collect(),
            ),
            (None, ObjectSpec::HalfEllipseShell { .. })
                if self.anchors.outer == Some(5) && self.anchors.inner == Some(5) =>
            {
                AnchorChoice::Select(AnchorParameters::half_shell())
            }
            (None, ObjectSpec::Ring { .. }) => {
                // A revolved section: fans in the ring's plane (xz; the generator's torus
                // axis is y), evenly over the full turn (docs/model.md §3.4 step 2).
                let fan = |count: u32, start: Real| DirectionSet::Fan {
                    a: UnitVec3::new_unchecked(Vec3::x()),
                    b: UnitVec3::new_unchecked(Vec3::z()),
                    count,
                    start,
                    end: start + std::f64::consts::TAU * (1.0 - 1.0 / Real::from(count.max(1))),
                };
                let (no, ni) = (
                    self.anchors.outer.unwrap_or(0),
                    self.anchors.inner.unwrap_or(0),
                );
                AnchorChoice::Select(AnchorParameters {
                    outer_directions: fan(no, 0.0),
                    outer_count: Some(no as usize),
                    inner_directions: fan(ni, std::f64::consts::PI / Real::from(ni.max(1))),
                    inner_count: Some(ni as usize),
                    ..AnchorParameters::default()
                })
            }
            (None, _) => {
                let defaults = AnchorParameters::default();
                AnchorChoice::Select(AnchorParameters::spread(
                    self.anchors.outer.unwrap_or(0) as usize,
                    self.anchors.inner.unwrap_or(0) as usize,
                    defaults.dedup_fraction,
                ))
            }
        };
        let fx = &self.effects;
        ModelParameters {
            anchors,
            force_law: match fx.contact_force {
                ContactForceLaw::Linear => ForceLawKind::Linear,
                ContactForceLaw::Duffing => ForceLawKind::Duffing,
            },
            rebuild_tolerance: self.model.rebuild_tolerance_m,
            skeleton: SkeletonParameters {
                youngs_modulus: self.material.youngs_pa,
                poisson_ratio: self.material.poisson,
                epsilon: self.model.epsilon_m,
                width_fraction: self.model.beam_width_fraction,
                straight_beams: fx.straight_beams,
                circular_beams: fx.circular_beams,
                tangential_load: fx.tangential_load,
                anchor_rule: match self.model.anchor_motion {
                    AnchorMotion::DepthShare => AnchorRule::DepthShare {
                        gamma: self.model.depth_share_gamma,
                    },
                    AnchorMotion::ReleasedEnd => AnchorRule::ReleasedEnd,
                },
                ..SkeletonParameters::default()
            },
            max_contacts: self.contact_capacity(),
            max_tools: self.tools.len(),
            // The model measures a later region's depth against the surface moved by earlier
            // regions' fields: with the same interpolation as the worker's.
            interp: self.interp_parameters(),
            ..ModelParameters::default()
        }
    }

    /// The anchors of `object` that the scene asks for (`[anchors]`).
    ///
    /// # Errors
    /// [`SceneBuildError::Anchors`] when they cannot be selected.
    pub fn anchor_set(&self, object: &ElasticObject) -> Result<AnchorSet, SceneBuildError> {
        Ok(match self.model_parameters(object).anchors {
            AnchorChoice::Select(p) => AnchorSet::select(object, &p)?,
            AnchorChoice::Explicit(v) => AnchorSet::from_vertices(object, &v)?,
        })
    }

    /// The precomputed tier's parameters (material and capacities of the scene).
    pub fn precomputed_parameters(&self) -> PrecomputedParameters {
        PrecomputedParameters {
            youngs_modulus: self.material.youngs_pa,
            poisson_ratio: self.material.poisson,
            max_contacts: self.contact_capacity(),
            max_tools: self.tools.len(),
        }
    }

    /// How the scene's object carries a load to its support, for the `skeleton` tier: a ring
    /// for the torus, a shell for the half shell and the tube (their wall), a solid for the
    /// ellipsoid; a mesh file is a shell of its minimum wall thickness when it has a hole, a
    /// solid otherwise.
    pub fn structure(&self, object: &ElasticObject) -> Structure {
        match &self.object {
            ObjectSpec::Ring {
                major_radius_m,
                tube_radius_m,
            } => Structure::Ring(RingGeometry {
                // the generator's torus: axis y, lowest point at the origin
                centre: Point3::new(0.0, 0.0, major_radius_m + tube_radius_m),
                axis: Vec3::y_axis(),
                major_radius: *major_radius_m,
                tube_radius: *tube_radius_m,
            }),
            ObjectSpec::HalfEllipseShell { wall_m, .. } => Structure::Shell { wall: *wall_m },
            ObjectSpec::HoledCylinder {
                outer_radius_m,
                inner_radius_m,
                height_m,
            } => Structure::Tube(TubeGeometry {
                // the generator's tube: axis z, base on z = 0
                base: Point3::origin(),
                axis: Vec3::z_axis(),
                outer_radius: *outer_radius_m,
                inner_radius: *inner_radius_m,
                height: *height_m,
            }),
            ObjectSpec::Ellipsoid { .. } => Structure::Solid,
            ObjectSpec::Mesh { has_hole: true, .. } => Structure::Shell {
                wall: object.min_wall_thickness(),
            },
            ObjectSpec::Mesh { .. } => Structure::Solid,
        }
    }

    /// The `skeleton` tier's parameters for `object`.
    pub fn physical_parameters(&self, object: &ElasticObject) -> PhysicalParameters {
        PhysicalParameters {
            youngs_modulus: self.material.youngs_pa,
            poisson_ratio: self.material.poisson,
            max_contacts: self.contact_capacity(),
            max_tools: self.tools.len(),
            rebuild_tolerance: self.model.rebuild_tolerance_m,
            structure: self.structure(object),
            calibration: Calibration::default(),
        }
    }

    /// The scene's model tier for `object`. The `precomputed` tier needs the `tables` of its
    /// finite-element precomputation (computed for `self.anchor_set(&object)`); the `paper`
    /// tier ignores them.
    ///
    /// # Errors
    /// [`SceneBuildError`] when the model cannot be built, or `NeedsTables`.
    pub fn build_model(
        &self,
        object: ElasticObject,
        tables: Option<ResponseTables>,
    ) -> Result<SceneModel, SceneBuildError> {
        Ok(match self.model.kind {
            ModelKind::Paper => {
                let params = self.model_parameters(&object);
                SceneModel::Paper(BeamSkeletonModel::new(object, &params)?)
            }
            ModelKind::Skeleton => {
                let anchors = self.anchor_set(&object)?;
                let params = self.physical_parameters(&object);
                SceneModel::Skeleton(PhysicalSkeletonModel::new(object, anchors, params)?)
            }
            ModelKind::Precomputed => {
                let tables = tables.ok_or(SceneBuildError::NeedsTables)?;
                let anchors = self.anchor_set(&object)?;
                SceneModel::Precomputed(PrecomputedModel::new(
                    object,
                    anchors,
                    tables,
                    self.precomputed_parameters(),
                )?)
            }
        })
    }

    /// The interpolator's parameters: the `log_falloff` effect picks the falloff once, here.
    pub fn interp_parameters(&self) -> InterpParameters {
        InterpParameters {
            falloff: if self.effects.log_falloff {
                Falloff::Logarithmic
            } else {
                Falloff::Linear
            },
            max_contacts: self.contact_capacity(),
            ..InterpParameters::default()
        }
    }

    /// How many contact regions the model and the interpolator are sized for: one without
    /// `multi_contact`, else two per tool (a finger can touch in two places at once).
    pub fn contact_capacity(&self) -> usize {
        if self.effects.multi_contact {
            2 * self.tools.len()
        } else {
            1
        }
    }

    /// The coefficients of the optional force effects.
    pub fn effect_coefficients(&self) -> EffectCoefficients {
        EffectCoefficients {
            damping: self.model.damping_ns_per_m,
            friction: self.model.friction_coefficient,
        }
    }

    /// Each tool's probe shape.
    pub fn probes(&self) -> Vec<Probe> {
        self.tools
            .iter()
            .map(|t| match t.shape {
                ToolShape::Sphere => Probe::Sphere { radius: t.radius_m },
                ToolShape::Capsule => Probe::Capsule {
                    radius: t.radius_m,
                    half_length: t.half_length_m.unwrap_or(0.0),
                },
            })
            .collect()
    }

    /// The scripted position \[m\] of tool `i` at time `t` \[s\]: its own motion, or the device's
    /// for a device-driven tool (`None` when the device plays no script, e.g. a real PHANTOM).
    pub fn scripted_tool_position(&self, i: usize, t: Real) -> Option<[Real; 3]> {
        let tool = self.tools.get(i)?;
        match tool.driven_by {
            DrivenBy::Script => tool.motion.as_ref().map(|m| m.position(t)),
            DrivenBy::Device => self.device.motion.as_ref().map(|m| m.position(t)),
        }
    }
}

fn nearest_vertex(object: &ElasticObject, p: &Point3) -> u32 {
    let mut best = (Real::INFINITY, 0u32);
    for (i, q) in object.mesh().positions().iter().enumerate() {
        let d = (q - p).norm_squared();
        if d < best.0 {
            best = (d, i as u32);
        }
    }
    best.1
}

/// The phases of loading a scene ([`HeadlessRun::with_progress`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadPhase {
    /// The object: the mesh (generated or read), its normals, curvatures and adjacency, its
    /// queries.
    Object,
    /// The model tier: the anchors, the contact tracker's bounding-volume hierarchy, the tier's
    /// own tables.
    Model,
    /// The interpolation weights (one Dijkstra per anchor).
    Interpolation,
    /// Loaded.
    Done,
}

impl LoadPhase {
    /// The phase in words.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Object => "object",
            Self::Model => "anchors and contact hierarchy",
            Self::Interpolation => "interpolation weights",
            Self::Done => "done",
        }
    }
}

/// A scene played headless: every tool follows its script, the model steps, and the mesh is
/// moved on demand as the worker moves it. What the figures, the scene tests and the benchmarks run; the
/// haptic server runs the same model on its servo thread with a real or simulated device.
pub struct HeadlessRun {
    scene: Scene,
    pipeline: ServoPipeline<SceneModel>,
    surface: TierSurface,
    out: TickOutput,
    tools: Vec<ToolState>,
    displacements: Vec<Vec3>,
    time: Real,
}

impl HeadlessRun {
    /// Builds the object, the model and the interpolator of `scene`.
    ///
    /// # Errors
    /// [`SceneBuildError`] when any of them cannot be built.
    pub fn new(scene: &Scene, base_dir: &Path) -> Result<Self, SceneBuildError> {
        Self::with_tables(scene, base_dir, None)
    }

    /// [`HeadlessRun::new`] with the response tables a `precomputed` scene needs.
    ///
    /// # Errors
    /// [`SceneBuildError`] when the object, the model or the interpolator cannot be built.
    pub fn with_tables(
        scene: &Scene,
        base_dir: &Path,
        tables: Option<ResponseTables>,
    ) -> Result<Self, SceneBuildError> {
        Self::with_progress(scene, base_dir, tables, &mut |_| {})
    }

    /// [`HeadlessRun::with_tables`], calling `progress` as each phase of the load starts (and
    /// with [`LoadPhase::Done`] at the end), so a caller can show a progress line or time the
    /// phases (`deform scene check` does both).
    ///
    /// # Errors
    /// [`SceneBuildError`] when the object, the model or the interpolator cannot be built.
    pub fn with_progress(
        scene: &Scene,
        base_dir: &Path,
        tables: Option<ResponseTables>,
        progress: &mut dyn FnMut(LoadPhase),
    ) -> Result<Self, SceneBuildError> {
        progress(LoadPhase::Object);
        let object = scene.build_object(base_dir)?;
        progress(LoadPhase::Model);
        let model = scene.build_model(object, tables)?;
        progress(LoadPhase::Interpolation);
        let interp =
            SurfaceInterpolator::new(model.object(), model.anchors(), &scene.interp_parameters())?;
        let skeleton = scene.physical_parameters(model.object());
        let surface =
            TierSurface::new(&model, interp, Some(skeleton), 2 * scene.tools.len().max(1))?;
        progress(LoadPhase::Done);
        let tools = scene
            .probes()
            .into_iter()
            .map(|probe| ToolState {
                world_t_tool: Iso3::identity(),
                probe,
                velocity: Vec3::zeros(),
            })
            .collect();
        let n = model.object().mesh().positions().len();
        let pipeline = ServoPipeline::new(model, &scene.effects, scene.effect_coefficients());
        let out = TickOutput::for_physics(&pipeline, scene.tools.len());
        Ok(Self {
            scene: scene.clone(),
            pipeline,
            surface,
            out,
            tools,
            displacements: vec![Vec3::zeros(); n],
            time: 0.0,
        })
    }

    /// Moves every tool to its scripted position at time `t` \[s\] and steps the model once.
    /// Tools without a script (a device-driven tool on a real device) stay where they are.
    pub fn step_to(&mut self, t: Real) {
        let dt = t - self.time;
        for (i, tool) in self.tools.iter_mut().enumerate() {
            if let Some(p) = self.scene.scripted_tool_position(i, t) {
                tool.move_to(p, dt);
            }
        }
        self.time = t;
        self.pipeline.step(&self.tools, &mut self.out);
    }

    /// The whole mesh from the latest step, as the worker draws it ([`TierSurface`]): the
    /// tier's own surface field (`skeleton`), the anchors carried by the load-path field
    /// (`precomputed`), else the anchors interpolated; the vertex displacements \[m\].
    pub fn interpolate(&mut self) -> &[Vec3] {
        self.surface.draw(
            self.pipeline.model(),
            &self.out.regions,
            &self.out.anchor_displacements,
            &mut self.displacements,
        );
        &self.displacements
    }

    /// The latest step's output (forces, torques, anchor displacements, regions, faults).
    pub fn output(&self) -> &TickOutput {
        &self.out
    }

    /// The model tier.
    pub fn model(&self) -> &SceneModel {
        self.pipeline.model()
    }

    /// The servo pipeline (its stages and their invocation counts).
    pub fn pipeline(&self) -> &ServoPipeline<SceneModel> {
        &self.pipeline
    }

    /// The tools' current states.
    pub fn tools(&self) -> &[ToolState] {
        &self.tools
    }

    /// The scene time of the latest step \[s\].
    pub fn time(&self) -> Real {
        self.time
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
}
