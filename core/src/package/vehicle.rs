//! Zero-copy view of one vehicle type in a package: the partitioned matrices of
//! (docs/full-order-model.md) over [free DOFs; track-following DOFs], with three track DOFs
//! (Y, Z, Θ at the contact reference point) per track-following body.

use core::cmp::Ordering::{Equal, Greater, Less};

use super::bytes::{f64_at, name_at, u32_at};
use super::format::{VehicleBlock, VehicleLayout, NAME_LEN, VEHICLE_FIXED_LEN};

/// One vehicle type of a validated package.
#[derive(Clone, Copy, Debug)]
pub struct VehicleView<'a> {
    bytes: &'a [u8],
    start: usize,
    layout: VehicleLayout,
}

impl<'a> VehicleView<'a> {
    pub(super) fn new(bytes: &'a [u8], start: usize) -> Option<Self> {
        let layout = VehicleLayout {
            nf: u32_at(bytes, start + 4)? as usize,
            nt: u32_at(bytes, start + 8)? as usize,
            np: u32_at(bytes, start + 12)? as usize,
        };
        Some(Self {
            bytes,
            start,
            layout,
        })
    }

    /// Counts of this type's free DOFs, track bodies and output points.
    pub fn layout(&self) -> VehicleLayout {
        self.layout
    }

    /// Type name.
    pub fn name(&self) -> &'a str {
        name_at(self.bytes, self.start + 16, NAME_LEN).unwrap_or("")
    }

    fn fixed(&self, i: usize) -> f64 {
        f64_at(self.bytes, self.start + 16 + NAME_LEN + 8 * i).unwrap_or(0.0)
    }

    /// Vehicle length over couplers \[m\].
    pub fn length(&self) -> f64 {
        self.fixed(0)
    }

    /// Wheel rolling radius r₀ \[m\] (0 for tyre contact points).
    pub fn wheel_radius(&self) -> f64 {
        self.fixed(1)
    }

    /// Contact half-spacing b \[m\].
    pub fn contact_half_spacing(&self) -> f64 {
        self.fixed(2)
    }

    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.fixed(3)
    }

    /// Value `i` of `block` (row-major for matrices); `None` past the block.
    pub fn value(&self, block: VehicleBlock, i: usize) -> Option<f64> {
        if i >= self.layout.len(block) {
            return None;
        }
        let off = self.start + VEHICLE_FIXED_LEN + 8 * (self.layout.offset(block) + i);
        f64_at(self.bytes, off)
    }

    /// Entry (r, c) of a matrix block with `cols` columns.
    pub fn entry(&self, block: VehicleBlock, r: usize, c: usize) -> Option<f64> {
        let cols = match block {
            VehicleBlock::TrackOffsets => 1,
            VehicleBlock::StaticLoads | VehicleBlock::GroundInfluence => 3,
            VehicleBlock::Mvv
            | VehicleBlock::Cvv
            | VehicleBlock::Kvv
            | VehicleBlock::CarbodyRows => self.layout.nf,
            VehicleBlock::Mww
            | VehicleBlock::Cww
            | VehicleBlock::Kww
            | VehicleBlock::Cvw
            | VehicleBlock::Kvw => 3 * self.layout.nt,
        };
        if c >= cols {
            return None;
        }
        self.value(block, r * cols + c)
    }

    /// Symmetric M, C, K blocks (relative tolerance 1e-9 of the largest entry)
    /// and a non-negative mass diagonal.
    pub(super) fn matrices_are_valid(&self) -> bool {
        let square = [
            (VehicleBlock::Mvv, self.layout.nf),
            (VehicleBlock::Cvv, self.layout.nf),
            (VehicleBlock::Kvv, self.layout.nf),
            (VehicleBlock::Mww, 3 * self.layout.nt),
            (VehicleBlock::Cww, 3 * self.layout.nt),
            (VehicleBlock::Kww, 3 * self.layout.nt),
        ];
        for (block, n) in square {
            let mut scale = 0.0f64;
            for i in 0..n * n {
                scale = scale.max(self.value(block, i).unwrap_or(0.0).abs());
            }
            for r in 0..n {
                for c in 0..r {
                    let a = self.entry(block, r, c).unwrap_or(f64::NAN);
                    let b = self.entry(block, c, r).unwrap_or(f64::NAN);
                    if !matches!(
                        (a - b).abs().partial_cmp(&(1e-9 * scale)),
                        Some(Less | Equal)
                    ) {
                        return false;
                    }
                }
                let is_mass = matches!(block, VehicleBlock::Mvv | VehicleBlock::Mww);
                let diag = self.entry(block, r, r).unwrap_or(-1.0);
                if is_mass && !matches!(diag.partial_cmp(&0.0), Some(Greater | Equal)) {
                    return false;
                }
            }
        }
        true
    }
}
