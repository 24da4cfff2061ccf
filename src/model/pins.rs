//! The nine pins of the implement (docs/model.md §3), one value per pin: their
//! positions in a [`Pose`](super::Pose), the hinge reactions at them in
//! [`Reactions`](super::Reactions).

use crate::math::Vec2;

/// Pin names in report order.
pub const PIN_NAMES: [&str; 9] = ["O", "A", "B", "C", "D", "E", "F", "G", "H"];

/// One vector (x, z) per pin, chassis frame; each field names the two bodies the pin
/// joins, the one on the chassis side first.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pins {
    /// chassis - boom
    pub o: Vec2,
    /// chassis - lift cylinders
    pub a: Vec2,
    /// lift cylinders - boom
    pub b: Vec2,
    /// chassis - tilt cylinder
    pub c: Vec2,
    /// tilt cylinder - bellcrank
    pub d: Vec2,
    /// boom - bellcrank
    pub e: Vec2,
    /// bellcrank - link
    pub f: Vec2,
    /// link - bucket
    pub g: Vec2,
    /// boom - bucket
    pub h: Vec2,
}

impl Pins {
    /// Every pin the same vector.
    pub fn splat(v: Vec2) -> Pins {
        Pins::from_values([v; 9])
    }

    /// The pins from their nine vectors in [`PIN_NAMES`] order.
    pub fn from_values([o, a, b, c, d, e, f, g, h]: [Vec2; 9]) -> Pins {
        Pins {
            o,
            a,
            b,
            c,
            d,
            e,
            f,
            g,
            h,
        }
    }

    /// The nine vectors in [`PIN_NAMES`] order.
    pub fn values(&self) -> [Vec2; 9] {
        [
            self.o, self.a, self.b, self.c, self.d, self.e, self.f, self.g, self.h,
        ]
    }

    /// The nine vectors with their names, in [`PIN_NAMES`] order.
    pub fn named(&self) -> [(&'static str, Vec2); 9] {
        let v = self.values();
        std::array::from_fn(|k| (PIN_NAMES[k], v[k]))
    }

    /// `op` of the two sets, pin by pin.
    pub fn zip_with(&self, other: &Pins, op: impl Fn(Vec2, Vec2) -> Vec2) -> Pins {
        let (a, b) = (self.values(), other.values());
        Pins::from_values(std::array::from_fn(|k| op(a[k], b[k])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::v2;

    #[test]
    fn values_and_names_follow_pin_names_order_and_round_trip() {
        // Pin k carries (k, -k): the order of values(), named() and from_values() is
        // PIN_NAMES' order, field by field.
        let p = Pins::from_values(std::array::from_fn(|k| v2(k as f64, -(k as f64))));
        assert_eq!(p.o, v2(0.0, 0.0));
        assert_eq!(p.e, v2(5.0, -5.0));
        assert_eq!(p.h, v2(8.0, -8.0));
        let named = p.named();
        assert_eq!(named.len(), 9);
        for (k, (name, v)) in named.iter().enumerate() {
            assert_eq!(*name, PIN_NAMES[k]);
            assert_eq!(*v, v2(k as f64, -(k as f64)));
        }
        assert_eq!(Pins::from_values(p.values()), p);
    }

    #[test]
    fn zip_with_and_splat_act_pin_by_pin() {
        let p = Pins::from_values(std::array::from_fn(|k| v2(k as f64, 1.0)));
        let s = p.zip_with(&Pins::splat(v2(10.0, 2.0)), |a, b| a + b);
        for (k, v) in s.values().iter().enumerate() {
            assert_eq!(*v, v2(k as f64 + 10.0, 3.0));
        }
    }
}
