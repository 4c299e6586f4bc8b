//! Strict loading: TOML -> [`Scene`], with every problem located (file, line, column, key).
use std::ops::Range;
use std::path::Path;

use toml::de::{DeTable, DeValue};

use super::types::*;
use crate::io::{MAX_SCENE_FILE_BYTES, read_limited_string};

/// Most anchors a scene may ask for: at most the capacity of the anchor frame on the wire
/// (`shm-protocol`'s `MAX_ANCHORS`; `wire-bridge` asserts it at compile time), so that every
/// loadable scene can be published.
pub const MAX_SCENE_ANCHORS: u32 = 64;
/// Most tools a scene may have (at most the wire's `MAX_TOOLS`, and two contact regions per
/// tool within its `MAX_CONTACTS`; asserted at compile time by `wire-bridge`).
pub const MAX_SCENE_TOOLS: usize = 8;

/// A scene file could not be loaded. Display: `file:line:column: key: problem`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {key}: {problem}")]
pub struct SceneLoadError {
    /// The file (or the label given to [`Scene::from_toml_str`]).
    pub file: String,
    /// 1-based line of the offending key or value (1 when unknown).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Dotted key path, e.g. `material.poisson` or `tools[1].radius_m` (`<file>` for the whole file).
    pub key: String,
    /// What is wrong and what would be valid.
    pub problem: SceneProblem,
}

/// What is wrong with a scene. Every variant says what would be valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SceneProblem {
    /// The file cannot be read. Fix: check the path and permissions.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// Not valid TOML. Fix: the message says where.
    #[error("invalid TOML: {0}")]
    Syntax(String),
    /// A key the format does not have (often a typo). Fix: use one of the listed keys.
    #[error("unknown key `{key}`; valid here: {valid}")]
    UnknownKey {
        /// The unknown key.
        key: String,
        /// The keys allowed at that place.
        valid: String,
    },
    /// A required key is absent. Fix: add it.
    #[error("missing required key `{0}`")]
    Missing(String),
    /// A value of the wrong type or an unknown name. Fix: the message says what is expected.
    #[error("invalid value: {0}")]
    Invalid(String),
    /// A number outside its range. Fix: use a value in the stated range.
    #[error("{value} is out of range: {valid}")]
    OutOfRange {
        /// The value as given.
        value: String,
        /// The valid range, with units.
        valid: String,
    },
    /// Keys that cannot go together. Fix: the message says which change resolves it.
    #[error("{0}")]
    Contradiction(String),
}

impl Scene {
    /// Loads and validates a scene file.
    ///
    /// # Errors
    /// A [`SceneLoadError`] naming the file, line, column, key and the problem.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneLoadError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let text = read_limited_string(path, MAX_SCENE_FILE_BYTES).map_err(|e| SceneLoadError {
            file: label.clone(),
            line: 1,
            column: 1,
            key: "<file>".into(),
            problem: SceneProblem::Io(e.to_string()),
        })?;
        Scene::from_toml_str(&text, &label)
    }

    /// Parses and validates a scene from TOML text; `file` labels the errors.
    ///
    /// # Errors
    /// A [`SceneLoadError`] naming `file`, the line, column, key and the problem.
    ///
    /// # Example
    /// ```
    /// use deform_core::scene::{Scene, SceneProblem};
    /// let bad = r#"
    /// name = "x"
    /// object = { kind = "ellipsoid" }
    /// material = { youngs_pa = 3e6, poisson = 0.7 }
    /// tools = [{ name = "probe", shape = "sphere", radius_m = 0.01, driven_by = "device" }]
    /// effects = { contact_force = "duffing", straight_beams = true }
    /// [device]
    /// driver = "simulated"
    /// motion = { kind = "sweep", from = [0, 0, 0.05], to = [0, 0, 0.03], period_s = 2 }
    /// "#;
    /// let e = Scene::from_toml_str(bad, "x.toml").unwrap_err();
    /// assert_eq!((e.line, e.key.as_str()), (4, "material.poisson"));
    /// assert!(matches!(e.problem, SceneProblem::OutOfRange { .. }));
    /// ```
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scene, SceneLoadError> {
        let doc = DeTable::parse(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            locate(
                text,
                file,
                span,
                "<file>".into(),
                SceneProblem::Syntax(first_line(e.message())),
            )
        })?;
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let key = path_at(doc.get_ref(), span.start)
                .map(|p| p.dotted())
                .unwrap_or_else(|| "<file>".into());
            let problem = classify(e.message());
            let key = match &problem {
                SceneProblem::UnknownKey { key: k, .. } | SceneProblem::Missing(k) => {
                    join_key(&key, k)
                }
                _ => key,
            };
            locate(text, file, span, key, problem)
        })?;
        if let Err((path, problem)) = validate(&scene) {
            let span = span_of(doc.get_ref(), &path).unwrap_or(0..0);
            return Err(locate(text, file, span, path.dotted(), problem));
        }
        Ok(scene)
    }
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or(s).trim().to_string()
}

/// Maps a serde message from the toml deserializer to a problem.
fn classify(msg: &str) -> SceneProblem {
    let msg = first_line(msg);
    let ticked: Vec<&str> = msg.split('`').skip(1).step_by(2).collect();
    if let Some(rest) = msg.strip_prefix("unknown field ") {
        let key = ticked.first().copied().unwrap_or(rest).to_string();
        let valid = if ticked.len() > 1 {
            ticked[1..].join(", ")
        } else {
            "none".into()
        };
        SceneProblem::UnknownKey { key, valid }
    } else if msg.starts_with("missing field ") {
        SceneProblem::Missing(ticked.first().copied().unwrap_or("?").to_string())
    } else {
        SceneProblem::Invalid(msg)
    }
}

/// For unknown and missing keys the span is the enclosing table; name the key inside it.
fn join_key(table_path: &str, key: &str) -> String {
    // If the span already points at the key itself, `path_at` found it.
    if table_path.ends_with(key) {
        return table_path.to_string();
    }
    if table_path == "<file>" || table_path.is_empty() {
        key.to_string()
    } else {
        format!("{table_path}.{key}")
    }
}

fn locate(
    text: &str,
    file: &str,
    span: Range<usize>,
    key: String,
    problem: SceneProblem,
) -> SceneLoadError {
    let start = span.start.min(text.len());
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    SceneLoadError {
        file: file.to_string(),
        line,
        column,
        key,
        problem,
    }
}

/// A key path into the document.
#[derive(Debug, Clone, Default)]
struct KeyPath(Vec<Seg>);

#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

impl KeyPath {
    fn new(root: &str) -> Self {
        KeyPath(vec![Seg::Key(root.into())])
    }
    fn key(mut self, k: &str) -> Self {
        self.0.push(Seg::Key(k.into()));
        self
    }
    fn index(mut self, i: usize) -> Self {
        self.0.push(Seg::Index(i));
        self
    }
    fn dotted(&self) -> String {
        let mut s = String::new();
        for seg in &self.0 {
            match seg {
                Seg::Key(k) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(k);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        if s.is_empty() { "<file>".into() } else { s }
    }
}

/// The span of the value (or, for a missing key, of the deepest existing parent) at `path`.
fn span_of(doc: &DeTable<'_>, path: &KeyPath) -> Option<Range<usize>> {
    let mut table = doc;
    let mut value: Option<&toml::Spanned<DeValue<'_>>> = None;
    let mut best: Option<Range<usize>> = None;
    for seg in &path.0 {
        match seg {
            Seg::Key(k) => {
                let t = match value.map(|v| v.get_ref()) {
                    None => table,
                    Some(DeValue::Table(t)) => t,
                    _ => return best,
                };
                let Some((key, v)) = t
                    .iter()
                    .find(|(key, _)| key.get_ref().as_ref() == k.as_str())
                else {
                    return best;
                };
                best = Some(key.span());
                value = Some(v);
                table = t;
            }
            Seg::Index(i) => {
                let Some(DeValue::Array(a)) = value.map(|v| v.get_ref()) else {
                    return best;
                };
                let Some(v) = a.get(*i) else { return best };
                best = Some(v.span());
                value = Some(v);
            }
        }
    }
    // Prefer the value's span for leaf scalars: it points at the number that is wrong.
    match value.map(|v| (v.get_ref(), v.span())) {
        Some((DeValue::Table(_), _)) | None => best,
        Some((_, s)) => Some(s),
    }
}

/// The key path of the smallest key or value span that contains `offset`, searching the
/// whole document (a `[table]` header's span does not cover the table's body, so containment
/// cannot be followed from the root).
fn path_at(doc: &DeTable<'_>, offset: usize) -> Option<KeyPath> {
    fn consider(
        best: &mut Option<(usize, KeyPath)>,
        span: Range<usize>,
        offset: usize,
        p: &KeyPath,
    ) {
        let hit = span.contains(&offset) || (span.is_empty() && span.start == offset);
        if hit && best.as_ref().is_none_or(|(len, _)| span.len() <= *len) {
            *best = Some((span.len(), p.clone()));
        }
    }
    fn walk_value(
        v: &toml::Spanned<DeValue<'_>>,
        offset: usize,
        path: &KeyPath,
        best: &mut Option<(usize, KeyPath)>,
    ) {
        consider(best, v.span(), offset, path);
        match v.get_ref() {
            DeValue::Table(t) => walk_table(t, offset, path, best),
            DeValue::Array(a) => {
                for (i, item) in a.iter().enumerate() {
                    walk_value(item, offset, &path.clone().index(i), best);
                }
            }
            _ => {}
        }
    }
    fn walk_table(
        t: &DeTable<'_>,
        offset: usize,
        path: &KeyPath,
        best: &mut Option<(usize, KeyPath)>,
    ) {
        for (k, v) in t.iter() {
            let p = path.clone().key(k.get_ref());
            consider(best, k.span(), offset, &p);
            walk_value(v, offset, &p, best);
        }
    }
    let mut best = None;
    walk_table(doc, offset, &KeyPath::default(), &mut best);
    best.map(|(_, p)| p)
}

type Check = Result<(), (KeyPath, SceneProblem)>;

fn out_of_range(path: KeyPath, value: f64, valid: &str) -> Check {
    Err((
        path,
        SceneProblem::OutOfRange {
            value: format!("{value}"),
            valid: valid.to_string(),
        },
    ))
}

/// `value` must be finite and satisfy `ok`.
fn check(path: KeyPath, value: f64, ok: bool, valid: &str) -> Check {
    if value.is_finite() && ok {
        Ok(())
    } else {
        out_of_range(path, value, valid)
    }
}

fn positive(path: KeyPath, v: f64) -> Check {
    check(path, v, v > 0.0, "must be a finite number > 0")
}

fn non_negative(path: KeyPath, v: f64) -> Check {
    check(path, v, v >= 0.0, "must be a finite number >= 0")
}

fn contradiction(path: KeyPath, msg: &str) -> Check {
    Err((path, SceneProblem::Contradiction(msg.to_string())))
}

fn vector(path: KeyPath, v: [f64; 3], nonzero: bool) -> Check {
    for (i, x) in v.iter().enumerate() {
        check(
            path.clone().index(i),
            *x,
            true,
            "must be a finite number [m]",
        )?;
    }
    if nonzero && norm(v) == 0.0 {
        return contradiction(path, "the direction must not be the zero vector");
    }
    Ok(())
}

fn validate_motion(p: KeyPath, m: &MotionSpec) -> Check {
    non_negative(p.clone().key("start_s"), m.start_s())?;
    match m {
        MotionSpec::PressHoldRelease {
            from,
            direction,
            travel_m,
            press_s,
            hold_s,
            release_s,
            pause_s,
            ..
        } => {
            vector(p.clone().key("from"), *from, false)?;
            vector(p.clone().key("direction"), *direction, true)?;
            positive(p.clone().key("travel_m"), *travel_m)?;
            positive(p.clone().key("press_s"), *press_s)?;
            non_negative(p.clone().key("hold_s"), *hold_s)?;
            positive(p.clone().key("release_s"), *release_s)?;
            non_negative(p.key("pause_s"), *pause_s)
        }
        MotionSpec::Keyframes { keys, .. } => {
            if keys.len() < 2 {
                return contradiction(
                    p.key("keys"),
                    "keyframes need at least two keys [t_s, x, y, z]",
                );
            }
            for (i, k) in keys.iter().enumerate() {
                for (j, x) in k.iter().enumerate() {
                    check(
                        p.clone().key("keys").index(i).index(j),
                        *x,
                        true,
                        "must be a finite number",
                    )?;
                }
                if i > 0 && k[0] <= keys[i - 1][0] {
                    return contradiction(
                        p.key("keys").index(i),
                        "key times must be strictly increasing",
                    );
                }
            }
            Ok(())
        }
        MotionSpec::Sweep {
            from, to, period_s, ..
        } => {
            vector(p.clone().key("from"), *from, false)?;
            vector(p.clone().key("to"), *to, false)?;
            positive(p.key("period_s"), *period_s)
        }
        MotionSpec::Sinusoid {
            centre,
            direction,
            amplitude_m,
            frequency_hz,
            ..
        } => {
            vector(p.clone().key("centre"), *centre, false)?;
            vector(p.clone().key("direction"), *direction, true)?;
            non_negative(p.clone().key("amplitude_m"), *amplitude_m)?;
            positive(p.key("frequency_hz"), *frequency_hz)
        }
    }
}

fn validate(s: &Scene) -> Check {
    if s.name.is_empty()
        || s.name.len() > 64
        || !s
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err((
            KeyPath::new("name"),
            SceneProblem::Invalid(format!(
                "`{}` is not a valid scene name: use 1-64 letters, digits, '-' or '_'",
                s.name
            )),
        ));
    }

    // object
    let o = KeyPath::new("object");
    match &s.object {
        ObjectSpec::Ring {
            major_radius_m,
            tube_radius_m,
        } => {
            positive(o.clone().key("major_radius_m"), *major_radius_m)?;
            positive(o.clone().key("tube_radius_m"), *tube_radius_m)?;
            if tube_radius_m >= major_radius_m {
                return out_of_range(
                    o.key("tube_radius_m"),
                    *tube_radius_m,
                    "must be smaller than major_radius_m (a ring has a hole)",
                );
            }
        }
        ObjectSpec::HalfEllipseShell {
            semi_axis_xy_m,
            semi_axis_z_m,
            wall_m,
        } => {
            positive(o.clone().key("semi_axis_xy_m"), *semi_axis_xy_m)?;
            positive(o.clone().key("semi_axis_z_m"), *semi_axis_z_m)?;
            positive(o.clone().key("wall_m"), *wall_m)?;
            let min_axis = semi_axis_xy_m.min(*semi_axis_z_m);
            if *wall_m >= 0.5 * min_axis {
                return out_of_range(
                    o.key("wall_m"),
                    *wall_m,
                    "must be less than half the smallest semi-axis",
                );
            }
        }
        ObjectSpec::HoledCylinder {
            outer_radius_m,
            inner_radius_m,
            height_m,
        } => {
            positive(o.clone().key("outer_radius_m"), *outer_radius_m)?;
            positive(o.clone().key("inner_radius_m"), *inner_radius_m)?;
            positive(o.clone().key("height_m"), *height_m)?;
            if inner_radius_m >= outer_radius_m {
                return out_of_range(
                    o.key("inner_radius_m"),
                    *inner_radius_m,
                    "must be smaller than outer_radius_m",
                );
            }
        }
        ObjectSpec::Ellipsoid { semi_axes_m } => {
            for (i, a) in semi_axes_m.iter().enumerate() {
                positive(o.clone().key("semi_axes_m").index(i), *a)?;
            }
        }
        ObjectSpec::Mesh { path, .. } => {
            let lower = path.to_ascii_lowercase();
            if !(lower.ends_with(".obj") || lower.ends_with(".stl")) {
                return Err((
                    o.key("path"),
                    SceneProblem::Invalid(format!("`{path}`: mesh files must be .obj or .stl")),
                ));
            }
        }
    }

    // material
    let m = KeyPath::new("material");
    positive(m.clone().key("youngs_pa"), s.material.youngs_pa)?;
    check(
        m.clone().key("poisson"),
        s.material.poisson,
        s.material.poisson > -1.0 && s.material.poisson < 0.5,
        "must be in (-1, 0.5)",
    )?;
    if let Some(rho) = s.material.density_kg_m3 {
        positive(m.key("density_kg_m3"), rho)?;
    }

    // anchors
    let a = KeyPath::new("anchors");
    match (&s.anchors.points, s.anchors.outer, s.anchors.inner) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return contradiction(
                a.key("points"),
                "give either explicit `points` or the counts `outer`/`inner`, not both",
            );
        }
        (Some(points), None, None) => {
            if points.is_empty() || points.len() > MAX_SCENE_ANCHORS as usize {
                return out_of_range(
                    a.key("points"),
                    points.len() as f64,
                    "the number of points must be in 1..=64",
                );
            }
            for (i, p) in points.iter().enumerate() {
                vector(a.clone().key("points").index(i), *p, false)?;
            }
        }
        (None, outer, inner) => {
            let (no, ni) = (outer.unwrap_or(0), inner.unwrap_or(0));
            if ni > 0 && !s.object.has_hole() {
                return contradiction(
                    a.key("inner"),
                    "inner (hole) anchors need an object with a hole; remove `inner` or choose another object",
                );
            }
            if no == 0 && ni == 0 {
                return out_of_range(
                    a.key("outer"),
                    0.0,
                    "at least one anchor is needed: outer >= 1",
                );
            }
            if no + ni > MAX_SCENE_ANCHORS {
                return out_of_range(
                    a.key("outer"),
                    f64::from(no + ni),
                    "outer + inner must be at most 64 (the anchor frame's capacity)",
                );
            }
        }
    }

    non_negative(
        KeyPath::new("support").key("bottom_height_m"),
        s.support.bottom_height_m,
    )?;

    // tools
    if s.tools.is_empty() {
        return Err((KeyPath::new("tools"), SceneProblem::Missing("tools".into())));
    }
    if s.tools.len() > MAX_SCENE_TOOLS {
        return out_of_range(
            KeyPath::new("tools"),
            s.tools.len() as f64,
            "at most 8 tools",
        );
    }
    for (i, t) in s.tools.iter().enumerate() {
        let p = KeyPath::new("tools").index(i);
        if s.tools[..i].iter().any(|u| u.name == t.name) {
            return contradiction(p.key("name"), "tool names must be unique");
        }
        positive(p.clone().key("radius_m"), t.radius_m)?;
        match (t.shape, t.half_length_m) {
            (ToolShape::Capsule, Some(h)) => positive(p.clone().key("half_length_m"), h)?,
            (ToolShape::Capsule, None) => {
                return Err((
                    p.key("half_length_m"),
                    SceneProblem::Missing("half_length_m (capsules need it)".into()),
                ));
            }
            (ToolShape::Sphere, Some(_)) => {
                return contradiction(
                    p.key("half_length_m"),
                    "a sphere has no half length; remove it or use shape = \"capsule\"",
                );
            }
            (ToolShape::Sphere, None) => {}
        }
        match (t.driven_by, &t.motion) {
            (DrivenBy::Script, Some(mo)) => validate_motion(p.key("motion"), mo)?,
            (DrivenBy::Script, None) => {
                return Err((
                    p.key("motion"),
                    SceneProblem::Missing("motion (a scripted tool needs its motion)".into()),
                ));
            }
            (DrivenBy::Device, Some(_)) => {
                return contradiction(
                    p.key("motion"),
                    "a device-driven tool moves with the device: put the motion under [device.motion]",
                );
            }
            (DrivenBy::Device, None) => {}
        }
    }

    // device
    let d = KeyPath::new("device");
    non_negative(d.clone().key("noise_m"), s.device.noise_m)?;
    non_negative(d.clone().key("quantisation_m"), s.device.quantisation_m)?;
    if let Some(c) = s.device.workspace_centre_m {
        vector(d.clone().key("workspace_centre_m"), c, false)?;
    }
    let device_tools = s.tools.iter().any(|t| t.driven_by == DrivenBy::Device);
    match (s.device.driver, &s.device.motion) {
        (DriverKind::Simulated, Some(mo)) => validate_motion(d.key("motion"), mo)?,
        (DriverKind::Simulated, None) if device_tools => {
            return Err((
                d.key("motion"),
                SceneProblem::Missing(
                    "motion (the simulated device plays a scripted motion)".into(),
                ),
            ));
        }
        (DriverKind::Replay | DriverKind::Openhaptics, Some(_)) => {
            return contradiction(
                d.key("motion"),
                "only the simulated driver plays a scripted motion; remove [device.motion] or use driver = \"simulated\"",
            );
        }
        _ => {}
    }

    // rates
    let r = KeyPath::new("rates");
    check(
        r.clone().key("servo_hz"),
        s.rates.servo_hz,
        (100.0..=10_000.0).contains(&s.rates.servo_hz),
        "must be in 100 ..= 10000 Hz",
    )?;
    check(
        r.key("graphics_hz"),
        s.rates.graphics_hz,
        (1.0..=240.0).contains(&s.rates.graphics_hz),
        "must be in 1 ..= 240 Hz",
    )?;

    // model
    let k = KeyPath::new("model");
    let md = &s.model;
    check(
        k.clone().key("depth_share_gamma"),
        md.depth_share_gamma,
        (0.0..=1.0).contains(&md.depth_share_gamma),
        "must be in [0, 1]",
    )?;
    non_negative(k.clone().key("rebuild_tolerance_m"), md.rebuild_tolerance_m)?;
    if md.precompute_level > 4 {
        return contradiction(
            k.clone().key("precompute_level"),
            "precompute_level must be in 0 ..= 4 (finite-element mesh level: higher is finer and slower)",
        );
    }
    check(
        k.clone().key("beam_width_fraction"),
        md.beam_width_fraction,
        md.beam_width_fraction > 0.0 && md.beam_width_fraction < 1.0,
        "must be in (0, 1) (a fraction of the minimum wall thickness)",
    )?;
    non_negative(k.clone().key("epsilon_m"), md.epsilon_m)?;
    non_negative(k.clone().key("damping_ns_per_m"), md.damping_ns_per_m)?;
    non_negative(
        k.clone().key("friction_coefficient"),
        md.friction_coefficient,
    )?;

    // faults
    for (i, f) in s.faults.iter().enumerate() {
        let p = KeyPath::new("faults").index(i);
        if !FAULT_KINDS.contains(&f.kind.as_str()) {
            return Err((
                p.key("kind"),
                SceneProblem::Invalid(format!(
                    "unknown fault kind `{}`; use one of {}",
                    f.kind,
                    FAULT_KINDS.join(", ")
                )),
            ));
        }
        check(
            p.clone().key("start_s"),
            f.start_s,
            (0.0..=1e6).contains(&f.start_s),
            "must be a finite number of seconds in 0 ..= 1e6",
        )?;
        if let Some(end) = f.end_s {
            check(
                p.key("end_s"),
                end,
                end > f.start_s && end <= 1e6,
                "must be a finite number of seconds > start_s and <= 1e6",
            )?;
        }
    }

    // effects: combinations
    let e = KeyPath::new("effects");
    let fx = &s.effects;
    if !fx.straight_beams && !fx.circular_beams {
        return contradiction(
            e.key("straight_beams"),
            "no skeleton: turn on straight_beams (convex objects) and/or circular_beams (objects with a hole)",
        );
    }
    if s.object.has_hole() && !fx.circular_beams {
        return contradiction(
            e.key("circular_beams"),
            &format!(
                "object `{}` has a hole, so beams that cross it must be circular: set circular_beams = true",
                s.object.kind()
            ),
        );
    }
    if fx.tangential_load && !fx.circular_beams {
        return contradiction(
            e.key("tangential_load"),
            "tangential_load is the circular beams' tangential end load: it needs circular_beams = true",
        );
    }
    if s.tools.len() > 1 && !fx.multi_contact {
        return contradiction(
            e.key("multi_contact"),
            &format!(
                "{} tools can touch the object at once: set multi_contact = true or keep one tool",
                s.tools.len()
            ),
        );
    }
    Ok(())
}
