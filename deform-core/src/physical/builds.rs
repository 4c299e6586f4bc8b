//! Region builds handed over: what a build of the `skeleton` tier needs ([`BuildRequest`]) and
//! gives ([`BuildResult`]), the one thing that runs them ([`ResponseSolver::build`]), and where
//! they run ([`BuildService`]).
//!
//! A region's build (its global compliance, its anchor responses and its cross compliances
//! with the other regions of the tick) costs from a few to hundreds of microseconds (the ring's
//! half-ring integrals, with 64 anchors); at 4-10 kHz that is several periods. So the tick does
//! not have to run it:
//!
//! ```text
//! tick k   : region new or moved past the rebuild tolerance -> BuildRequest (Copy, fixed size)
//!            BuildService::submit   (inline: built now; threaded: handed over, wait-free)
//! tick k.. : BuildService::receive  -> applied to the region's slot when it is still the same
//!            region (a result for a slot reassigned since is dropped)
//! meanwhile: a moved region keeps its previous build; a new region is felt through the
//!            interim compliance (nearest precomputed sample) and moves no anchor
//! ```
//!
//! Without a service the model builds inline, in the tick that needs it, exactly as before the
//! hand-over existed: `HeadlessRun`, `deform scene run`, the figures and the tests are
//! deterministic. [`InlineBuilds`] is the same as a service (for tests of the plumbing); the
//! haptic server's builder thread (`haptic_server::rt::builds`) is the threaded one.
//!
//! Requests and results are plain `Copy` records of fixed capacity
//! ([`MAX_BUILD_ANCHORS`], [`MAX_BUILD_PARTNERS`]), so a service can move them through
//! preallocated queues without allocating on the servo thread.
use super::{LoadSite, ResponseSolver};
use crate::math::{Mat3, Point3, Real, UnitVec3, Vec3};

/// Most anchors a build carries (the wire carries 64).
pub const MAX_BUILD_ANCHORS: usize = 128;

/// Most other regions a build computes its cross compliances with.
pub const MAX_BUILD_PARTNERS: usize = 31;

/// Where a unit load acts: the contact point, its outward normal, the contact radius \[m\] and
/// the surface's mean curvature there \[1/m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildSite {
    /// Contact point P \[m\].
    pub point: Point3,
    /// Outward normal at P.
    pub normal: UnitVec3,
    /// Contact radius \[m\].
    pub radius: Real,
    /// Mean curvature of the surface at P \[1/m\].
    pub curvature: Real,
    /// Distance of P to the support along the mesh edges \[m\] (infinite where the structure
    /// needs none: a dome's membrane field vanishes at its clamp).
    pub support_distance: Real,
}

impl BuildSite {
    const ORIGIN: Self = Self {
        point: Point3::new(0.0, 0.0, 0.0),
        normal: UnitVec3::new_unchecked(Vec3::new(0.0, 0.0, 1.0)),
        radius: 0.0,
        curvature: 0.0,
        support_distance: Real::INFINITY,
    };
}

/// Another region of the tick a build couples with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildPartner {
    /// Its slot in the model.
    pub slot: u16,
    /// Its region identity.
    pub region: u32,
    /// Where it loads the object.
    pub site: BuildSite,
}

/// One region build to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildRequest {
    /// The region's slot in the model.
    pub slot: u16,
    /// The region's identity.
    pub region: u32,
    /// Increasing over the model's life: a result older than the slot's region is dropped.
    pub ticket: u64,
    /// Where the region loads the object.
    pub site: BuildSite,
    /// The other regions of the tick (the first `partner_count`).
    pub partners: [BuildPartner; MAX_BUILD_PARTNERS],
    /// How many `partners` are set.
    pub partner_count: usize,
}

impl BuildRequest {
    /// An empty request (slot 0, no partners).
    #[must_use]
    pub fn empty() -> Self {
        Self {
            slot: 0,
            region: u32::MAX,
            ticket: 0,
            site: BuildSite::ORIGIN,
            partners: [BuildPartner {
                slot: 0,
                region: u32::MAX,
                site: BuildSite::ORIGIN,
            }; MAX_BUILD_PARTNERS],
            partner_count: 0,
        }
    }
}

/// The coupling of a built region with one partner.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrossTerm {
    /// The partner's slot.
    pub slot: u16,
    /// The partner's region identity.
    pub region: u32,
    /// `n_p . G_s(P_p) n_s`: the normal motion at the partner per newton at this region \[m/N\].
    pub to_partner: Real,
    /// `n_s . G_p(P_s) n_p`: the normal motion here per newton at the partner \[m/N\].
    pub from_partner: Real,
}

/// One finished region build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildResult {
    /// The request's slot.
    pub slot: u16,
    /// The request's region.
    pub region: u32,
    /// The request's ticket.
    pub ticket: u64,
    /// The point it was built at \[m\].
    pub point: Point3,
    /// The global compliance at the point \[m/N\].
    pub compliance: Mat3,
    /// Each anchor's response \[m/N\] (the first `anchor_count`).
    pub anchors: [Mat3; MAX_BUILD_ANCHORS],
    /// How many `anchors` are set.
    pub anchor_count: usize,
    /// The couplings with the request's partners (the first `cross_count`).
    pub cross: [CrossTerm; MAX_BUILD_PARTNERS],
    /// How many `cross` are set.
    pub cross_count: usize,
}

impl BuildResult {
    /// An empty result on the heap (it is about 10 KB).
    #[must_use]
    pub fn boxed() -> Box<Self> {
        let empty = Self {
            slot: 0,
            region: u32::MAX,
            ticket: 0,
            point: Point3::origin(),
            compliance: Mat3::zeros(),
            anchors: [Mat3::zeros(); MAX_BUILD_ANCHORS],
            anchor_count: 0,
            cross: [CrossTerm::default(); MAX_BUILD_PARTNERS],
            cross_count: 0,
        };
        Box::new(empty) // rt-ok: built before the loop (the model, the builder thread)
    }
}

/// Where the region builds run (module docs). Both calls are made on the servo thread, so an
/// implementation must not allocate, lock or block in them. (`Sync` so that a model can be
/// read from several threads, as the worker does for its surface field; the calls come from
/// one thread.)
pub trait BuildService: Send + Sync {
    /// Hands `request` over; `false` when there is no room (the model retries next tick).
    fn submit(&mut self, request: &BuildRequest) -> bool;
    /// Writes the oldest finished build into `into` and returns `true`, or returns `false` when
    /// none is ready.
    fn receive(&mut self, into: &mut BuildResult) -> bool;
}

/// A build service that builds in `submit`, on the calling thread (module docs): the same
/// results as no service, through the service's path.
#[derive(Debug, Clone)]
pub struct InlineBuilds {
    solver: ResponseSolver,
    ready: Vec<BuildResult>,
    head: usize,
    count: usize,
}

impl InlineBuilds {
    /// A service running `solver`, holding up to `capacity` finished builds.
    #[must_use]
    pub fn new(solver: ResponseSolver, capacity: usize) -> Self {
        Self {
            solver,
            ready: (0..capacity.max(1))
                .map(|_| *BuildResult::boxed())
                .collect(),
            head: 0,
            count: 0,
        }
    }
}

impl BuildService for InlineBuilds {
    fn submit(&mut self, request: &BuildRequest) -> bool {
        if self.count == self.ready.len() {
            return false;
        }
        let i = (self.head + self.count) % self.ready.len();
        self.solver.build(request, &mut self.ready[i]);
        self.count += 1;
        true
    }

    fn receive(&mut self, into: &mut BuildResult) -> bool {
        if self.count == 0 {
            return false;
        }
        *into = self.ready[self.head];
        self.head = (self.head + 1) % self.ready.len();
        self.count -= 1;
        true
    }
}

impl ResponseSolver {
    /// Runs one region build (module docs): the global compliance and the anchor responses at
    /// the request's site, and the cross compliances with its partners, into `out`. Counted
    /// per thread ([`crate::physics::region_builds_on_this_thread`]). Allocation-free.
    pub fn build(&self, request: &BuildRequest, out: &mut BuildResult) {
        crate::physics::count_region_build();
        let site = load_site(&request.site);
        let n_anchors = self.targets.len().min(MAX_BUILD_ANCHORS);
        let partners = &request.partners[..request.partner_count.min(MAX_BUILD_PARTNERS)];
        out.slot = request.slot;
        out.region = request.region;
        out.ticket = request.ticket;
        out.point = request.site.point;
        out.anchor_count = n_anchors;
        out.cross_count = partners.len();
        out.anchors[..n_anchors].fill(Mat3::zeros());
        let mut at_partner = [Mat3::zeros(); MAX_BUILD_PARTNERS];
        // the anchors, then the partners' points, under this region's unit load
        let targets = self.targets[..n_anchors]
            .iter()
            .copied()
            .chain(partners.iter().map(|p| {
                (
                    p.site.point,
                    p.site.normal.into_inner(),
                    p.site.support_distance,
                )
            }));
        out.compliance = self.responses_to(&site, targets, false, |j, g| {
            if j < n_anchors {
                out.anchors[j] = g;
            } else if let Some(slot) = at_partner.get_mut(j - n_anchors) {
                *slot = g;
            }
        });
        let n = request.site.normal.into_inner();
        for (i, p) in partners.iter().enumerate() {
            let np = p.site.normal.into_inner();
            // this region's point under the partner's unit load
            let mut here = Mat3::zeros();
            let _ = self.responses_to(
                &load_site(&p.site),
                std::iter::once((request.site.point, n, request.site.support_distance)),
                false,
                |_, g| here = g,
            );
            out.cross[i] = CrossTerm {
                slot: p.slot,
                region: p.region,
                to_partner: np.dot(&(at_partner[i] * n)),
                from_partner: n.dot(&(here * np)),
            };
        }
    }
}

fn load_site(s: &BuildSite) -> LoadSite {
    LoadSite {
        point: s.point,
        normal: s.normal,
        radius: s.radius,
        curvature: s.curvature,
    }
}
