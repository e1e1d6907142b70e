//! From a [`BridgeSpec`] to a frame model: nodes, members, bearings.
//!
//! Layout: the girder shear centre lies at z = 0 and follows straight chords
//! between supports; bearing seats lie `bearing_depth` below it; each pier is
//! a cap over a column whose base is fixed. Nodes are numbered span by span
//! (girder nodes, then the pier under the span's end) so that the stiffness
//! profile stays narrow.
//!
//! Chords on a curve: the chord of span j joins the points of the track at
//! its supports moved outward by half the span's sagitta f = R(1 − cos(L/2R)),
//! so that the track centre is f/2 inside the girder centreline at the
//! supports and f/2 outside at midspan (eccentricity balanced about zero),
//! plus the constant `alignment.eccentricity`.

use nalgebra::Vector3;

use super::element::Section;
use super::geometry::Alignment;
use super::spec::BridgeSpec;

/// A node; fixed nodes (pier bases) carry no DOFs.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Position \[m\].
    pub position: Vector3<f64>,
    /// Heading of the local track direction at this node \[rad from X\].
    pub heading: f64,
    /// All six DOFs restrained.
    pub fixed: bool,
}

/// What a member is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemberKind {
    /// Girder element of span `0`.
    Girder(usize),
    /// Pier column element of pier `0`.
    Column(usize),
    /// Pier cap of pier `0`.
    Cap(usize),
}

/// A frame element between two nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    /// End nodes (from, to).
    pub nodes: [usize; 2],
    /// Section and material.
    pub section: Section,
    /// Girder, column or cap.
    pub kind: MemberKind,
}

/// A bearing between a girder node and a pier-top node (or the ground), acting
/// at the bearing seat, which each side reaches through a rigid offset. In
/// bearing axes (x along the girder chord, z up) the relative motion at the
/// seat is held to zero in y, z and roll, and in x too for a fixed bearing;
/// pitch and yaw are free, and x is free for a movable bearing. The held
/// components are exact constraints (master: the support; slave: the girder
/// node), as in Xia et al.'s master-and-slave DOFs, not penalty springs.
#[derive(Clone, Debug, PartialEq)]
pub struct Bearing {
    /// Girder node above the bearing.
    pub girder_node: usize,
    /// Pier-top node, or `None` for an abutment / rigid support.
    pub support_node: Option<usize>,
    /// Bearing seat position \[m\].
    pub seat: Vector3<f64>,
    /// Unit vector along the girder chord (the bearing's x axis).
    pub axis: Vector3<f64>,
    /// Longitudinally fixed (true) or movable.
    pub fixed: bool,
}

impl Bearing {
    /// Relative-motion components (x, y, z, roll, pitch, yaw in bearing axes)
    /// left free by the bearing.
    pub fn released(&self) -> Vec<usize> {
        if self.fixed {
            vec![4, 5]
        } else {
            vec![0, 4, 5]
        }
    }
}

/// One span's girder chord and elements.
#[derive(Clone, Debug, PartialEq)]
pub struct SpanChord {
    /// Arc length of the track at the span's first support \[m\].
    pub s_start: f64,
    /// Arc length at its last support \[m\].
    pub s_end: f64,
    /// Chord start point (girder shear centre) \[m\].
    pub a: Vector3<f64>,
    /// Chord end point \[m\].
    pub b: Vector3<f64>,
    /// Girder members along the chord, in order.
    pub members: Vec<usize>,
}

impl SpanChord {
    /// Unit vector along the chord.
    pub fn axis(&self) -> Vector3<f64> {
        (self.b - self.a).normalize()
    }

    /// Chord length \[m\].
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }
}

/// The frame model of a bridge.
#[derive(Clone, Debug)]
pub struct FrameModel {
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Members.
    pub members: Vec<Member>,
    /// Bearings.
    pub bearings: Vec<Bearing>,
    /// Span chords.
    pub spans: Vec<SpanChord>,
    /// Plan alignment of the track.
    pub alignment: Alignment,
    /// Rail head above the shear centre \[m\].
    pub rail_height: f64,
}

fn girder_section(spec: &BridgeSpec) -> Section {
    let g = &spec.girder;
    Section {
        youngs_modulus: g.youngs_modulus,
        shear_modulus: g.youngs_modulus / (2.0 * (1.0 + g.poisson_ratio)),
        area: g.area,
        i_y: g.i_vertical,
        i_z: g.i_lateral,
        torsion_constant: g.torsion_constant,
        mass_per_length: g.mass_per_length + g.added_mass_per_length,
        torsional_mass_per_length: g
            .torsional_mass_per_length
            .unwrap_or(g.mass_per_length * (g.i_vertical + g.i_lateral) / g.area),
    }
}

fn pier_sections(p: &super::spec::PierSpec) -> (Section, Section) {
    let g = p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio));
    let column = Section {
        youngs_modulus: p.youngs_modulus,
        shear_modulus: g,
        area: p.area,
        i_y: p.inertia,
        i_z: p.inertia,
        torsion_constant: p.torsion_constant.unwrap_or(2.0 * p.inertia),
        mass_per_length: p.density * p.area,
        torsional_mass_per_length: p.density * 2.0 * p.inertia,
    };
    let cap = Section {
        area: p.cap.area,
        i_y: p.cap.inertia,
        i_z: p.cap.inertia,
        torsion_constant: 2.0 * p.cap.inertia,
        mass_per_length: p.density * p.cap.area,
        torsional_mass_per_length: p.density * 2.0 * p.cap.inertia,
        ..column
    };
    (column, cap)
}

fn add_node(m: &mut FrameModel, position: Vector3<f64>, heading: f64, fixed: bool) -> usize {
    m.nodes.push(Node {
        position,
        heading,
        fixed,
    });
    m.nodes.len() - 1
}

/// Builds the frame model. The spec must have been validated.
pub fn build_frame(spec: &BridgeSpec) -> FrameModel {
    let alignment = Alignment {
        curvature: spec.alignment.radius.map_or(0.0, |r| 1.0 / r),
    };
    let girder = girder_section(spec);
    let units = spec.units();
    let depth = spec.girder.bearing_depth;
    let supports: Vec<f64> = std::iter::once(0.0)
        .chain(spec.spans.iter().scan(0.0, |s, l| {
            *s += l;
            Some(*s)
        }))
        .collect();
    // Chord offset (outward, i.e. along −n) per unit: half the sagitta of its longest span.
    let unit_of_span: Vec<usize> = units
        .iter()
        .enumerate()
        .flat_map(|(u, r)| r.clone().map(move |_| u))
        .collect();
    let unit_offset: Vec<f64> = units
        .iter()
        .map(|r| {
            let longest = spec.spans[r.clone()].iter().copied().fold(0.0, f64::max);
            0.5 * alignment.sagitta(longest) + spec.alignment.eccentricity
        })
        .collect();
    let chord_point = |support: usize, unit: usize| {
        let s = supports[support];
        alignment.position(s) - alignment.normal(s) * unit_offset[unit]
    };

    let mut m = FrameModel {
        nodes: Vec::new(),
        members: Vec::new(),
        bearings: Vec::new(),
        spans: Vec::new(),
        alignment,
        rail_height: spec.alignment.rail_height,
    };
    // Girder node at each end of the unit; interior supports share one node.
    let mut last_girder_node: Option<usize> = None;
    let mut pier_top: Vec<Option<usize>> = vec![None; supports.len()];
    let mut bearing_requests: Vec<(usize, usize, usize, bool)> = Vec::new(); // (girder node, support, span, fixed)
    for (j, &len) in spec.spans.iter().enumerate() {
        let unit = unit_of_span[j];
        let unit_range = &units[unit];
        let (a, b) = (chord_point(j, unit), chord_point(j + 1, unit));
        let heading = (b - a).y.atan2((b - a).x);
        let n_el = {
            let n = (len / spec.mesh.girder_element_length).ceil() as usize;
            (n + n % 2).max(2)
        };
        let start_node = match (j == unit_range.start, last_girder_node) {
            (false, Some(n)) => n,
            _ => {
                let n = add_node(&mut m, a, heading, false);
                bearing_requests.push((n, j, j, j == unit_range.start));
                n
            }
        };
        let mut prev = start_node;
        let mut members = Vec::with_capacity(n_el);
        for e in 1..=n_el {
            let p = a + (b - a) * (e as f64 / n_el as f64);
            let node = add_node(&mut m, p, heading, false);
            m.members.push(Member {
                nodes: [prev, node],
                section: girder,
                kind: MemberKind::Girder(j),
            });
            members.push(m.members.len() - 1);
            prev = node;
        }
        m.spans.push(SpanChord {
            s_start: supports[j],
            s_end: supports[j + 1],
            a,
            b,
            members,
        });
        bearing_requests.push((prev, j + 1, j, false));
        last_girder_node = Some(prev);
        // The pier under the end of this span, right after the span's nodes.
        let interior = j + 1 < spec.spans.len();
        if let (true, Some(p)) = (interior, &spec.piers) {
            let (column, cap) = pier_sections(p);
            let s = supports[j + 1];
            // The pier stands under the end of this span's chord.
            let seat = b - Vector3::z() * depth;
            let psi = alignment.heading(s);
            let top = add_node(&mut m, seat, psi, false);
            let cap_bottom = add_node(&mut m, seat - Vector3::z() * p.cap.height, psi, false);
            m.members.push(Member {
                nodes: [cap_bottom, top],
                section: cap,
                kind: MemberKind::Cap(j),
            });
            let h = p.heights[j];
            let n_col = ((h / spec.mesh.pier_element_length).ceil() as usize).max(2);
            let mut upper = cap_bottom;
            for e in 1..=n_col {
                let z = e as f64 / n_col as f64 * h;
                let below_cap = m.nodes[cap_bottom].position - Vector3::z() * z;
                let node = add_node(&mut m, below_cap, psi, e == n_col);
                m.members.push(Member {
                    nodes: [node, upper],
                    section: column,
                    kind: MemberKind::Column(j),
                });
                upper = node;
            }
            pier_top[j + 1] = Some(top);
        }
    }
    for (girder_node, support, span, _) in &bearing_requests {
        let unit = &units[unit_of_span[*span]];
        let fixed = *support == unit.start;
        let chord = &m.spans[*span];
        let seat = m.nodes[*girder_node].position - Vector3::z() * depth;
        m.bearings.push(Bearing {
            girder_node: *girder_node,
            support_node: pier_top[*support],
            seat,
            axis: chord.axis(),
            fixed,
        });
    }
    m
}

impl FrameModel {
    /// The top node of each pier's column (pier order), where the cap and
    /// bearings sit.
    pub fn pier_tops(&self) -> Vec<usize> {
        let mut tops: Vec<(usize, usize)> = Vec::new();
        for mem in &self.members {
            if let MemberKind::Column(p) = mem.kind {
                let top = mem.nodes.into_iter().max_by(|a, b| {
                    self.nodes[*a]
                        .position
                        .z
                        .total_cmp(&self.nodes[*b].position.z)
                });
                let Some(top) = top else { continue };
                match tops.iter_mut().find(|(q, _)| *q == p) {
                    Some(slot) if self.nodes[top].position.z > self.nodes[slot.1].position.z => {
                        slot.1 = top;
                    }
                    Some(_) => {}
                    None => tops.push((p, top)),
                }
            }
        }
        tops.sort_by_key(|(p, _)| *p);
        tops.into_iter().map(|(_, n)| n).collect()
    }

    /// Total mass of the members \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.members
            .iter()
            .map(|mem| {
                let [a, b] = mem.nodes;
                mem.section.mass_per_length
                    * (self.nodes[b].position - self.nodes[a].position).norm()
            })
            .sum()
    }
}
