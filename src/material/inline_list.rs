//! [`InlineList`]: a short list kept on the stack, for what a shade hands the renderer at
//! every hit (its specular rays, its ambient lobes). Almost always zero to two items, which
//! a `Vec` would allocate and free per hit; a longer list (many rough-lobe samples with
//! `-ss` > 1.5) moves to the heap.

use super::scatter::{AmbientLobe, Medium, SpawnKind, SpecularRay};
use std::ops::Deref;

/// The specular rays of one hit (mirror and transmitted ray, or a few lobe samples).
pub type SpecularRays = InlineList<SpecularRay, 2>;
/// The ambient lobes of one hit (front and back at most).
pub type AmbientLobes = InlineList<AmbientLobe, 2>;

// Placeholders for the unused inline slots.
impl Default for SpecularRay {
    fn default() -> Self {
        SpecularRay {
            dir: glam::DVec3::ZERO,
            weight: super::Rgb::BLACK,
            adjust: 1.0,
            kind: SpawnKind::Reflected,
            medium: Medium::Inherit,
        }
    }
}

impl Default for AmbientLobe {
    fn default() -> Self {
        AmbientLobe {
            weight: super::Rgb::BLACK,
            normal: glam::DVec3::ZERO,
            transmitted: false,
        }
    }
}

/// Up to `N` items inline, more on the heap. Reads as a slice.
#[derive(Clone, Debug)]
pub struct InlineList<T: Copy + Default, const N: usize> {
    len: usize,
    inline: [T; N],
    /// Every item once more than `N` were pushed (then `inline` is unused).
    spill: Vec<T>,
}

impl<T: Copy + Default, const N: usize> InlineList<T, N> {
    pub fn new() -> Self {
        InlineList {
            len: 0,
            inline: [T::default(); N],
            spill: Vec::new(),
        }
    }

    pub fn push(&mut self, item: T) {
        if self.len < N {
            self.inline[self.len] = item;
        } else {
            if self.len == N {
                self.spill.reserve(2 * N);
                self.spill.extend_from_slice(&self.inline);
            }
            self.spill.push(item);
        }
        self.len += 1;
    }
}

impl<T: Copy + Default, const N: usize> Default for InlineList<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Copy + Default, const N: usize> Deref for InlineList<T, N> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        if self.len <= N {
            &self.inline[..self.len]
        } else {
            &self.spill
        }
    }
}

impl<T: Copy + Default + PartialEq, const N: usize> PartialEq for InlineList<T, N> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<T: Copy + Default, const N: usize> From<Vec<T>> for InlineList<T, N> {
    fn from(items: Vec<T>) -> Self {
        let mut list = InlineList::new();
        for item in items {
            list.push(item);
        }
        list
    }
}

impl<T: Copy + Default, const N: usize> FromIterator<T> for InlineList<T, N> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        let mut list = InlineList::new();
        for item in iter {
            list.push(item);
        }
        list
    }
}

/// Iterates a list by value.
pub struct IntoIter<T: Copy + Default, const N: usize> {
    list: InlineList<T, N>,
    next: usize,
}

impl<T: Copy + Default, const N: usize> Iterator for IntoIter<T, N> {
    type Item = T;

    fn next(&mut self) -> Option<T> {
        let item = self.list.get(self.next).copied();
        self.next += usize::from(item.is_some());
        item
    }
}

impl<T: Copy + Default, const N: usize> IntoIterator for InlineList<T, N> {
    type Item = T;
    type IntoIter = IntoIter<T, N>;

    fn into_iter(self) -> IntoIter<T, N> {
        IntoIter {
            list: self,
            next: 0,
        }
    }
}

impl<'a, T: Copy + Default, const N: usize> IntoIterator for &'a InlineList<T, N> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_lists_stay_inline_and_long_ones_keep_every_item_in_order() {
        let mut l: InlineList<u32, 2> = InlineList::new();
        assert!(l.is_empty());
        l.push(1);
        l.push(2);
        assert_eq!(&*l, &[1, 2]);
        assert!(l.spill.is_empty());
        for k in 3..=7 {
            l.push(k);
        }
        assert_eq!(&*l, &[1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(
            l.clone().into_iter().collect::<Vec<_>>(),
            vec![1, 2, 3, 4, 5, 6, 7]
        );
        let from: InlineList<u32, 2> = vec![9, 8, 7].into();
        assert_eq!(&*from, &[9, 8, 7]);
        assert_eq!((&from).into_iter().count(), 3);
    }
}
