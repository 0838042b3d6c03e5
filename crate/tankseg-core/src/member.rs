//! One identity for a plate or member of the tank: its class and instance, as the labels carry
//! them (the contract: instance 0 for a hull surface, 1-based for webframes and stringer decks),
//! and the one table from a point's (label code, instance) to what belongs to that member.

use crate::class::Class;

/// A hull surface, webframe or stringer deck: its class and, for webframes and stringer decks,
/// its 1-based index (0 for a hull surface).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Member {
    pub class: Class,
    pub instance: u16,
}

impl Member {
    /// A hull surface's: instance 0.
    pub fn hull(class: Class) -> Member {
        Member { class, instance: 0 }
    }

    /// The `k`-th (0-based) member of a numbered class: instance `k + 1`.
    pub fn numbered(class: Class, k: usize) -> Member {
        Member {
            class,
            instance: k as u16 + 1,
        }
    }

    /// Its id in the report: the hull key, or `webframe:3` / `stringer_deck:2` (1-based).
    pub fn id(&self) -> String {
        if self.instance > 0 {
            format!("{}:{}", self.class.key(), self.instance)
        } else {
            self.class.key().to_string()
        }
    }

    /// The member a report's id names, as its points are labelled: a hull key, `webframe:3`,
    /// `stringer_deck:2`, or `stiffener:inner_side:12` (class stiffener, its labels' instance).
    pub fn from_id(id: &str) -> Option<Member> {
        let mut parts = id.split(':');
        let class = Class::from_key(parts.next()?)?;
        let number = |s: Option<&str>| s?.parse::<u16>().ok().filter(|&n| n > 0);
        let member = match class {
            Class::Webframe | Class::StringerDeck => Member {
                class,
                instance: number(parts.next())?,
            },
            Class::Stiffener => {
                let plate = crate::HullSurface::from_key(parts.next()?)?;
                let n = number(parts.next())?.min(999);
                Member {
                    class,
                    instance: crate::stiffeners::instance(plate, n),
                }
            }
            c if c.hull_surface().is_some() => Member::hull(c),
            _ => return None,
        };
        parts.next().is_none().then_some(member)
    }
}

/// A value per member, found from a point's label code and instance by two table lookups (scan
/// order alternates between plates: a search per point costs more than the pass around it).
pub struct MemberIndex<T> {
    by_code: Vec<Vec<Option<T>>>,
}

impl<T: Clone> MemberIndex<T> {
    pub fn new(entries: impl IntoIterator<Item = (Member, T)>) -> MemberIndex<T> {
        let mut by_code: Vec<Vec<Option<T>>> = vec![Vec::new(); 256];
        for (m, value) in entries {
            let slots = &mut by_code[m.class.code() as usize];
            let i = m.instance as usize;
            if slots.len() <= i {
                slots.resize(i + 1, None);
            }
            slots[i] = Some(value);
        }
        MemberIndex { by_code }
    }

    /// The value of the member a point labelled `code`, `instance` belongs to.
    #[inline]
    pub fn get(&self, code: u8, instance: u16) -> Option<&T> {
        self.by_code[code as usize].get(instance as usize)?.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_finds_its_member_by_code_and_instance() {
        let index = MemberIndex::new([
            (Member::hull(Class::Bottom), 'b'),
            (Member::numbered(Class::Webframe, 2), 'w'),
        ]);
        assert_eq!(index.get(Class::Bottom.code(), 0), Some(&'b'));
        assert_eq!(index.get(Class::Webframe.code(), 3), Some(&'w'));
        assert_eq!(index.get(Class::Webframe.code(), 1), None);
        assert_eq!(index.get(Class::Webframe.code(), 60_000), None);
        assert_eq!(index.get(255, 0), None);
        assert_eq!(
            Member::numbered(Class::StringerDeck, 1).id(),
            "stringer_deck:2"
        );
        assert_eq!(Member::hull(Class::InnerSide).id(), "inner_side");
    }

    /// A report's ids name the members as their points are labelled, and back.
    #[test]
    fn an_id_names_its_members_points() {
        for m in [
            Member::hull(Class::Hopper),
            Member::numbered(Class::Webframe, 4),
            Member::numbered(Class::StringerDeck, 0),
        ] {
            assert_eq!(Member::from_id(&m.id()), Some(m));
        }
        let l12 = Member::from_id("stiffener:inner_side:12").unwrap();
        assert_eq!((l12.class, l12.instance), (Class::Stiffener, 4012));
        for bad in [
            "",
            "webframe",
            "webframe:0",
            "webframe:x",
            "webframe:3:1",
            "stiffener:inner_side",
            "stiffener:webframe:2",
            "other",
            "noise",
            "deck:1",
            "hull",
        ] {
            assert_eq!(Member::from_id(bad), None, "{bad}");
        }
    }
}
