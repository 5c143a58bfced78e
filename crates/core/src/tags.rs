//! Region and face tags. Ids are fixed (not assigned in order of appearance) so that a solver
//! set-up written for one case keeps working for the next: `lumen` is always region 1 and
//! `lumen_wall` always face 1, whichever layers a case has.
//!
//! # Gmsh physical ids
//!
//! Gmsh physical groups are numbered per dimension, but some clients (OpenFOAM's `gmshToFoam`)
//! name zones and patches by the number alone, so a physical volume must never share its
//! number with a physical surface. MSH files therefore carry face tags under their own id and
//! regions under [`Region::gmsh_physical_id`] = [`GMSH_VOLUME_OFFSET`] + region id (lumen
//! 1001, ilt 1002, intima 1003, media 1004, adventitia 1005, wall 1006, intima_ilt 1007). Face
//! ids are 1..=6 (layer boundaries), 11..=72 (caps, `10 * region + 1` or `+ 2`, regions
//! 1..=7), 101..=106, 201..=206 (extensions) and 311..=372 (a branch's outlet caps,
//! `300 + 10 * region + branch`), all below [`MAX_FACE_ID`] = 372 < 1000, so
//! the two ranges are disjoint (checked by the tests below). Entity tags (MSH 4.1) and
//! elementary tags (MSH 2.2) of volumes stay the region id.

/// Added to a region id to give its Gmsh physical volume id, above every face id.
pub const GMSH_VOLUME_OFFSET: u32 = 1000;

/// The largest id a [`FaceTag`] has (`BranchOutlet(Region::IltIntima, Branch::RightIliac)`).
pub const MAX_FACE_ID: u32 = 372;

/// A daughter branch of a bifurcation, named as its outlet tags name it. Anatomical left is
/// +x in the idealized frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Branch {
    LeftIliac,
    RightIliac,
}

impl Branch {
    pub const ALL: [Branch; 2] = [Branch::LeftIliac, Branch::RightIliac];

    /// 1 for the left iliac, 2 for the right: the last digit of its outlet tags' ids.
    pub fn id(self) -> u32 {
        match self {
            Branch::LeftIliac => 1,
            Branch::RightIliac => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Branch::LeftIliac => "left_iliac",
            Branch::RightIliac => "right_iliac",
        }
    }
}

/// A volume region of the aneurysm model, from the axis outwards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Region {
    Lumen,
    Ilt,
    Intima,
    Media,
    Adventitia,
    /// The three wall layers merged into one region (the common case: real tissue shows no
    /// distinct layers).
    Wall,
    /// AneuPy's `aneurysm_intima_ILT`: thrombus and intima as one solid.
    IltIntima,
}

impl Region {
    /// The fixed positive id, used for `ModelRegionID` and Gmsh physical groups.
    pub fn id(self) -> u32 {
        match self {
            Region::Lumen => 1,
            Region::Ilt => 2,
            Region::Intima => 3,
            Region::Media => 4,
            Region::Adventitia => 5,
            Region::Wall => 6,
            Region::IltIntima => 7,
        }
    }

    /// The id of the region's Gmsh physical volume, [`GMSH_VOLUME_OFFSET`] + [`Region::id`],
    /// never equal to a face id (see the module docs).
    pub fn gmsh_physical_id(self) -> u32 {
        GMSH_VOLUME_OFFSET + self.id()
    }

    /// The short name used in tags and file names.
    pub fn name(self) -> &'static str {
        match self {
            Region::Lumen => "lumen",
            Region::Ilt => "ilt",
            Region::Intima => "intima",
            Region::Media => "media",
            Region::Adventitia => "adventitia",
            Region::Wall => "wall",
            Region::IltIntima => "intima_ilt",
        }
    }

    /// AneuPy's file name for the same solid, for users who compare the two tools.
    pub fn aneupy_name(self) -> &'static str {
        match self {
            Region::Lumen => "aneurysm_fluid",
            Region::IltIntima => "aneurysm_intima_ILT",
            Region::Media => "media_solid",
            Region::Adventitia => "adventitia_solid",
            Region::Ilt => "ILT",
            Region::Intima => "intima_solid",
            Region::Wall => "aneurysm_solid",
        }
    }

    pub const ALL: [Region; 7] = [
        Region::Lumen,
        Region::Ilt,
        Region::Intima,
        Region::Media,
        Region::Adventitia,
        Region::Wall,
        Region::IltIntima,
    ];

    pub fn from_id(id: u32) -> Option<Region> {
        Region::ALL.into_iter().find(|r| r.id() == id)
    }
}

/// A face tag: the id carried by every boundary triangle, from the sweep to the file.
///
/// Layer boundaries (the tube surfaces) have ids 1..=6; the end caps of region `r` have ids
/// `10 * r.id() + 1` (inlet) and `10 * r.id() + 2` (outlet).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaceTag {
    /// The lumen wall: the fluid-solid interface of an FSI model.
    LumenWall,
    /// The thrombus' outer surface against the intima (layered wall).
    IltIntima,
    IntimaMedia,
    MediaAdventitia,
    OuterWall,
    /// The thrombus' outer surface against a merged wall.
    IltWall,
    Inlet(Region),
    Outlet(Region),
    /// A layer-boundary surface (its tag given by id, 1..=6) on the straight flow extension
    /// added before the inlet: id 100 + base, name `<base>_inlet_extension`.
    InletExtension(u8),
    /// The same on the extension after the outlet: id 200 + base, `<base>_outlet_extension`.
    OutletExtension(u8),
    /// The outlet cap of region `r` at the end of a daughter branch: id 300 + 10 r + branch,
    /// name `<region>_outlet_<branch>` (`lumen_outlet_left_iliac`).
    BranchOutlet(Region, Branch),
}

impl FaceTag {
    pub fn id(self) -> u32 {
        match self {
            FaceTag::LumenWall => 1,
            FaceTag::IltIntima => 2,
            FaceTag::IntimaMedia => 3,
            FaceTag::MediaAdventitia => 4,
            FaceTag::OuterWall => 5,
            FaceTag::IltWall => 6,
            FaceTag::Inlet(r) => 10 * r.id() + 1,
            FaceTag::Outlet(r) => 10 * r.id() + 2,
            FaceTag::InletExtension(b) => 100 + b as u32,
            FaceTag::OutletExtension(b) => 200 + b as u32,
            FaceTag::BranchOutlet(r, b) => 300 + 10 * r.id() + b.id(),
        }
    }

    /// Whether this is an end cap (an inlet or outlet, of the vessel or of a branch): a patch
    /// where flow enters or leaves, not a wall.
    pub fn is_cap(self) -> bool {
        matches!(self, FaceTag::Inlet(_) | FaceTag::Outlet(_) | FaceTag::BranchOutlet(..))
    }

    /// The tag of this boundary surface where it runs along a flow extension.
    pub fn on_extension(self, inlet: bool) -> FaceTag {
        let base = self.id() as u8;
        if inlet {
            FaceTag::InletExtension(base)
        } else {
            FaceTag::OutletExtension(base)
        }
    }

    pub fn name(self) -> String {
        match self {
            FaceTag::LumenWall => "lumen_wall".into(),
            FaceTag::IltIntima => "ilt_intima".into(),
            FaceTag::IntimaMedia => "intima_media".into(),
            FaceTag::MediaAdventitia => "media_adventitia".into(),
            FaceTag::OuterWall => "outer_wall".into(),
            FaceTag::IltWall => "ilt_wall".into(),
            FaceTag::Inlet(r) => format!("{}_inlet", r.name()),
            FaceTag::Outlet(r) => format!("{}_outlet", r.name()),
            FaceTag::InletExtension(b) => {
                format!("{}_inlet_extension", FaceTag::from_id(b as u32).map(|t| t.name()).unwrap_or_default())
            }
            FaceTag::OutletExtension(b) => {
                format!("{}_outlet_extension", FaceTag::from_id(b as u32).map(|t| t.name()).unwrap_or_default())
            }
            FaceTag::BranchOutlet(r, b) => format!("{}_outlet_{}", r.name(), b.name()),
        }
    }

    pub fn from_id(id: u32) -> Option<FaceTag> {
        let fixed = [
            FaceTag::LumenWall,
            FaceTag::IltIntima,
            FaceTag::IntimaMedia,
            FaceTag::MediaAdventitia,
            FaceTag::OuterWall,
            FaceTag::IltWall,
        ];
        if let Some(t) = fixed.into_iter().find(|t| t.id() == id) {
            return Some(t);
        }
        for (base, inlet) in [(100, true), (200, false)] {
            if (base + 1..=base + 6).contains(&id) {
                let b = (id - base) as u8;
                return Some(if inlet { FaceTag::InletExtension(b) } else { FaceTag::OutletExtension(b) });
            }
        }
        if id > 300 {
            let region = Region::from_id((id - 300) / 10)?;
            let branch = Branch::ALL.into_iter().find(|b| b.id() == id % 10)?;
            return Some(FaceTag::BranchOutlet(region, branch));
        }
        let region = Region::from_id(id / 10)?;
        match id % 10 {
            1 => Some(FaceTag::Inlet(region)),
            2 => Some(FaceTag::Outlet(region)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_and_are_unique() {
        let mut tags: Vec<FaceTag> = vec![
            FaceTag::LumenWall,
            FaceTag::IltIntima,
            FaceTag::IntimaMedia,
            FaceTag::MediaAdventitia,
            FaceTag::OuterWall,
            FaceTag::IltWall,
        ];
        for r in Region::ALL {
            tags.push(FaceTag::Inlet(r));
            tags.push(FaceTag::Outlet(r));
            for b in Branch::ALL {
                tags.push(FaceTag::BranchOutlet(r, b));
            }
            assert_eq!(Region::from_id(r.id()), Some(r));
        }
        for b in 1..=6 {
            tags.push(FaceTag::InletExtension(b));
            tags.push(FaceTag::OutletExtension(b));
        }
        assert_eq!(FaceTag::InletExtension(1).name(), "lumen_wall_inlet_extension");
        assert_eq!(FaceTag::OuterWall.on_extension(false), FaceTag::OutletExtension(5));
        assert_eq!(FaceTag::BranchOutlet(Region::Lumen, Branch::LeftIliac).name(), "lumen_outlet_left_iliac");
        assert_eq!(FaceTag::BranchOutlet(Region::Wall, Branch::RightIliac).id(), 362);
        let mut ids: Vec<u32> = tags.iter().map(|t| t.id()).collect();
        for t in &tags {
            assert_eq!(FaceTag::from_id(t.id()), Some(*t));
        }
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), tags.len());
        assert!(ids.iter().all(|&i| i > 0));
        // Gmsh physical volume ids never equal a face id.
        assert_eq!(ids.last(), Some(&MAX_FACE_ID));
        for r in Region::ALL {
            assert!(r.gmsh_physical_id() > MAX_FACE_ID && !ids.contains(&r.gmsh_physical_id()));
            assert_eq!(r.gmsh_physical_id(), GMSH_VOLUME_OFFSET + r.id());
        }
        const { assert!(MAX_FACE_ID < GMSH_VOLUME_OFFSET) };
    }
}
