//! Rows of equal width in one allocation: a trajectory's coordinates, velocities, accelerations
//! and multipliers, one row per output time.

use std::ops::Index;

/// Rows of equal width stored one after another in one vector: row `i` is
/// `values[i · width .. (i + 1) · width]`. Indexing gives the row as a slice, so that
/// `rows[i][j]` reads entry `j` of row `i`.
///
/// A trajectory collects one row per output time; storing them in one vector instead of a
/// vector each spares an allocation per row and quantity (four per sample of a run).
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Rows {
    values: Vec<f64>,
    width: usize,
    len: usize,
}

impl Rows {
    /// No rows yet, of `width` entries each, with room for `rows` of them.
    pub(crate) fn with_capacity(width: usize, rows: usize) -> Rows {
        Rows {
            values: Vec::with_capacity(width.saturating_mul(rows)),
            width,
            len: 0,
        }
    }

    /// Appends a row. It must have the rows' width (checked in debug builds): the rows are
    /// filled by the library from the model's own dimensions.
    pub(crate) fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width, "a row of the wrong width");
        self.values.extend_from_slice(row);
        self.len += 1;
    }

    /// Entries per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Row `i`, `None` past the last.
    pub fn get(&self, i: usize) -> Option<&[f64]> {
        (i < self.len).then(|| &self.values[i * self.width..(i + 1) * self.width])
    }

    /// The first row.
    pub fn first(&self) -> Option<&[f64]> {
        self.get(0)
    }

    /// The last row.
    pub fn last(&self) -> Option<&[f64]> {
        self.len.checked_sub(1).and_then(|i| self.get(i))
    }

    /// The rows in order.
    pub fn iter(&self) -> RowIter<'_> {
        RowIter {
            rows: self,
            front: 0,
            back: self.len,
        }
    }

    /// Every entry, row after row.
    pub fn as_flat(&self) -> &[f64] {
        &self.values
    }

    /// Column `j`: entry `j` of every row.
    pub fn column(&self, j: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.iter().map(move |row| row[j])
    }
}

impl Index<usize> for Rows {
    type Output = [f64];

    /// Row `i`; panics past the last row, as a slice's index does.
    fn index(&self, i: usize) -> &[f64] {
        match self.get(i) {
            Some(row) => row,
            None => panic!("row {i} of {} rows", self.len),
        }
    }
}

impl<'a> IntoIterator for &'a Rows {
    type Item = &'a [f64];
    type IntoIter = RowIter<'a>;

    fn into_iter(self) -> RowIter<'a> {
        self.iter()
    }
}

/// The rows of [`Rows`] in order, as slices.
#[derive(Clone, Debug)]
pub struct RowIter<'a> {
    rows: &'a Rows,
    front: usize,
    back: usize,
}

impl<'a> Iterator for RowIter<'a> {
    type Item = &'a [f64];

    fn next(&mut self) -> Option<&'a [f64]> {
        if self.front == self.back {
            return None;
        }
        self.front += 1;
        self.rows.get(self.front - 1)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.back - self.front;
        (n, Some(n))
    }
}

impl DoubleEndedIterator for RowIter<'_> {
    fn next_back(&mut self) -> Option<Self::Item> {
        if self.front == self.back {
            return None;
        }
        self.back -= 1;
        self.rows.get(self.back)
    }
}

impl ExactSizeIterator for RowIter<'_> {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_read_back_as_pushed() {
        let mut r = Rows::with_capacity(3, 2);
        r.push(&[1.0, 2.0, 3.0]);
        r.push(&[4.0, 5.0, 6.0]);
        assert_eq!((r.len(), r.width()), (2, 3));
        assert_eq!(&r[1], &[4.0, 5.0, 6.0]);
        assert_eq!(r[0][2], 3.0);
        assert_eq!(r.get(2), None);
        assert_eq!(r.last(), Some(&[4.0, 5.0, 6.0][..]));
        let rows: Vec<&[f64]> = r.iter().collect();
        assert_eq!(rows, [&[1.0, 2.0, 3.0][..], &[4.0, 5.0, 6.0][..]]);
        assert_eq!(r.iter().rev().next(), Some(&[4.0, 5.0, 6.0][..]));
        assert_eq!(r.column(1).collect::<Vec<_>>(), [2.0, 5.0]);
        assert_eq!(r.as_flat(), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn rows_of_no_entries_still_count() {
        // A run without constraints has an empty row of multipliers per sample.
        let mut r = Rows::with_capacity(0, 4);
        for _ in 0..3 {
            r.push(&[]);
        }
        assert_eq!(r.len(), 3);
        assert_eq!(r.iter().count(), 3);
        assert!(r[2].is_empty());
        assert_eq!(r.get(3), None);
    }
}
