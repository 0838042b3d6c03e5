//! Which unit the scan is written in (not in the paper, whose scans are in metres). Exporters write
//! feet, inches and millimetres, and nothing in an XYZ, PLY or PCD file says which; every
//! threshold of the method is in metres, so a tank in feet is three times too large for all of
//! them and answers wrongly, without an error.
//!
//! The tank's size says most of it: its bulk (the central 90 % on each axis) measures
//! `frame.min_extent_m` to `frame.max_extent_m` in few units, often one (a tank in millimetres
//! measures tens of thousands, which is no tank in metres, feet or inches). Where two units fit
//! (metres and feet overlap from 10 to 150), its members decide: [`super::up`] tries the stages on
//! a sample and takes the unit in which the webframes and stringer decks stand as far apart as a
//! tank's do (`frame.units_min_spacing_m` to `frame.units_max_spacing_m`). The cloud is converted to
//! metres before any stage, and the report says from what (`input.units`). `frame.units`
//! (`--units`) sets it instead.

use crate::config::Config;
use crate::error::{Result, TanksegError};
use crate::geometry::Bulk;
use crate::tank::{Cloud, Units};

/// The units a scan may be in: the one it is taken in first, and the others its size allows.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    pub assumed: Units,
    pub others: Vec<Units>,
    /// The bulk's largest side, in the file's own unit (`None` where the unit was given).
    pub extent: Option<f64>,
}

impl Choice {
    /// One unit, nothing else considered.
    pub fn only(units: Units) -> Choice {
        Choice {
            assumed: units,
            others: Vec::new(),
            extent: None,
        }
    }

    /// What one unit of `other` is in metres taken as `self.assumed`.
    pub fn scale_of(&self, other: Units) -> f32 {
        (other.metres() / self.assumed.metres()) as f32
    }
}

/// The units in which `cloud` is the size of a tank, in the order exporters use them
/// ([`Units::ALL`]). A cloud too small in any unit is taken in metres (the frame stage then says
/// it is too small for a tank); one too large in any unit is refused.
pub fn by_size(cloud: &Cloud, cfg: &Config) -> Result<Choice> {
    let Some(bulk) = Bulk::of(&cloud.points) else {
        return Ok(Choice::only(cfg.frame.units.unwrap_or(Units::Metres)));
    };
    let extent = bulk.extent() as f64;
    let (lo, hi) = (cfg.frame.min_extent_m as f64, cfg.frame.max_extent_m as f64);
    let fits: Vec<Units> = Units::ALL
        .into_iter()
        .filter(|u| (lo..=hi).contains(&(extent * u.metres())))
        .collect();
    if let Some(units) = cfg.frame.units {
        // Given: taken, unless no tank is that size in it (every stage would then answer about
        // points a thousand times too far apart or too close).
        if fits.contains(&units) {
            return Ok(Choice::only(units));
        }
        let instead = fits.first().map_or(String::new(), |u| {
            format!(
                "; in {} it would measure {:.1} m",
                u.name(),
                extent * u.metres()
            )
        });
        return Err(TanksegError::NotATank {
            reason: format!(
                "taken in {} (as given), it measures {:.1} m across, and cargo tanks measure \
                 {lo}–{hi} m{instead}: give its unit (--units), or leave it to be found \
                 (--units auto)",
                units.name(),
                extent * units.metres()
            ),
        });
    }
    match fits.split_first() {
        Some((&assumed, others)) => Ok(Choice {
            assumed,
            others: others.to_vec(),
            extent: Some(extent),
        }),
        None if extent < lo => Ok(Choice::only(Units::Metres)),
        None => Err(TanksegError::WrongUnits { extent }),
    }
}

/// What the report's warnings say of a scan converted from `units` by its size alone.
pub fn said_by_size(choice: &Choice) -> Option<String> {
    let extent = choice.extent?;
    (choice.assumed != Units::Metres && choice.others.is_empty()).then(|| {
        format!(
            "the scan measures {extent:.0} across, which only in {} is the size of a cargo tank \
             ({:.1} m): taken as {} and converted to metres (report.json input.units; --units sets \
             it)",
            choice.assumed.name(),
            extent * choice.assumed.metres(),
            choice.assumed.name(),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec3, Vec3};

    /// A box of points `side` units along, a third as wide and high.
    fn sized(side: f32) -> Cloud {
        let points = (0..2000)
            .map(|i| {
                let t = i as f32 / 2000.0;
                Vec3::new(
                    t * side,
                    (t * 7.0).fract() * side / 3.0,
                    (t * 13.0).fract() * side / 3.0,
                )
            })
            .collect();
        Cloud::new(DVec3::ZERO, points)
    }

    #[test]
    fn the_size_names_the_units_it_allows() {
        let cfg = Config::default();
        let choice = |side: f32| by_size(&sized(side), &cfg).unwrap();
        // A 30 m tank: metres, or a 9 m one in feet.
        let m = choice(30.0);
        assert_eq!(
            (m.assumed, m.others.as_slice()),
            (Units::Metres, &[Units::Feet][..])
        );
        // The same tank in millimetres: nothing else makes it a tank.
        let mm = choice(30_000.0);
        assert_eq!((mm.assumed, mm.others.len()), (Units::Millimetres, 0));
        assert!(said_by_size(&mm).unwrap().contains("millimetres"));
        // A 30 m tank in inches (1063 for its bulk), or a 10.6 m one in centimetres.
        let inches = choice(1181.0);
        assert_eq!(
            (inches.assumed, inches.others.as_slice()),
            (Units::Inches, &[Units::Centimetres][..])
        );
        // 300 across: 82 m in feet or 6.9 m in inches (its bulk, 270): feet first.
        let ft = choice(300.0);
        assert_eq!(
            (ft.assumed, ft.others.as_slice()),
            (Units::Feet, &[Units::Inches][..])
        );
        // Too large in any unit.
        assert!(matches!(
            by_size(&sized(1.0e7), &cfg),
            Err(TanksegError::WrongUnits { .. })
        ));
        // Given, it is taken.
        let given = Config {
            frame: crate::config::FrameConfig {
                units: Some(Units::Feet),
                ..Default::default()
            },
            ..Default::default()
        };
        assert_eq!(
            by_size(&sized(30.0), &given).unwrap(),
            Choice::only(Units::Feet)
        );
        // ...unless no tank is that size in it.
        let e = by_size(&sized(30_000.0), &given).unwrap_err().to_string();
        assert!(
            e.contains("taken in feet (as given), it measures 8225.0 m across"),
            "{e}"
        );
        assert!(e.contains("in millimetres it would measure 27.0 m"), "{e}");
    }
}
