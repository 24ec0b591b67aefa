//! The parameter assignments of a grid, case by case, computed from the
//! case's index.

use toml::Value;

/// The parameter assignments of a grid, case by case: the cartesian product
/// of the axes (first axis slowest), then the explicit cases.
#[derive(Debug, Clone)]
pub(super) struct Assignments {
    /// Each axis's entries, each entry the (parameter, value) pairs it sets.
    axes: Vec<Vec<Vec<(String, Value)>>>,
    /// Number of cases of the product (0 when there are only explicit cases).
    product: usize,
    /// The explicit cases.
    explicit: Vec<Vec<(String, Value)>>,
}

impl Assignments {
    pub(super) fn new(
        axes: Vec<Vec<Vec<(String, Value)>>>,
        explicit: &[toml::Table],
    ) -> Assignments {
        let product = if axes.is_empty() && !explicit.is_empty() {
            0
        } else {
            axes.iter().map(Vec::len).product()
        };
        Assignments {
            axes,
            product,
            explicit: explicit
                .iter()
                .map(|c| c.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
                .collect(),
        }
    }

    pub(super) fn len(&self) -> usize {
        self.product + self.explicit.len()
    }

    /// The axis entries (or the explicit case) that make case `index`,
    /// in axis order: the product's index in mixed radix, first axis
    /// slowest.
    pub(super) fn entries(&self, index: usize) -> impl Iterator<Item = &[(String, Value)]> + '_ {
        let explicit = index
            .checked_sub(self.product)
            .map(|i| self.explicit[i].as_slice());
        let mut stride = self.product;
        let product = self
            .axes
            .iter()
            .filter(move |_| index < self.product)
            .map(move |entries| {
                stride /= entries.len();
                entries[(index / stride) % entries.len()].as_slice()
            });
        explicit.into_iter().chain(product)
    }

    /// The value case `index` gives parameter `name`, if any.
    pub(super) fn value(&self, index: usize, name: &str) -> Option<&Value> {
        self.entries(index)
            .find_map(|e| e.iter().find(|(n, _)| n == name).map(|p| &p.1))
    }

    /// The (parameter, value) pairs of case `index`, in axis order.
    pub(super) fn get(&self, index: usize) -> Vec<(String, Value)> {
        self.entries(index).flatten().cloned().collect()
    }
}
