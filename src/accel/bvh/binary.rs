//! The binary tree as the parallel build leaves it ([`Piece`]: the nodes built on one thread,
//! and the pieces built on others), read in place through [`At`] by the collapse to wide
//! nodes, never copied into one array.

use super::build::SBox;
use super::{BLOCK, blocks};

/// A binary node: inner (two children) or a leaf over `refs[first..first + count]`.
#[derive(Clone, Copy)]
pub(super) struct Node2 {
    pub(super) bounds: SBox,
    /// Inner: index of the left child, or [`UNLINKED`] when the children are pieces of their
    /// own; leaf: first primitive.
    pub(super) first: u32,
    /// Inner: index of the right child, or of the children's pieces in [`Piece::split`]; leaf:
    /// its first block, once numbered.
    pub(super) right: u32,
    /// Leaf: primitive count; inner: 0.
    pub(super) count: u32,
}

/// A binary tree as the parallel build leaves it: the nodes built on one thread (root first,
/// child indices local to `nodes`), and for each node whose two subtrees were built on their
/// own, the two pieces (the node's `first` is then [`UNLINKED`] and its `right` their index in
/// `split`). The tree is read in place ([`At`]), never copied into one array.
pub(super) struct Piece {
    pub(super) nodes: Vec<Node2>,
    pub(super) split: Vec<(Piece, Piece)>,
}

/// [`Node2::first`] of an inner node whose children are pieces of their own.
pub(super) const UNLINKED: u32 = u32::MAX;

impl Piece {
    /// Inner nodes of the whole tree.
    pub(super) fn inner_count(&self) -> usize {
        let own = self.nodes.iter().filter(|n| n.count == 0).count();
        own + self.split.iter().map(|(l, r)| l.inner_count() + r.inner_count()).sum::<usize>()
    }

    /// Numbers the leaves' blocks from `out.len()` on, in tree order (this piece's nodes, then
    /// its split pieces in turn): each leaf's first block goes into its (otherwise unused)
    /// `right`, and each block's first item and item count onto `out`.
    pub(super) fn number_leaves(&mut self, out: &mut Vec<(u32, u32)>) {
        for n in self.nodes.iter_mut().filter(|n| n.count > 0) {
            n.right = out.len() as u32;
            for b in 0..blocks(n.count as usize) as u32 {
                let first = b * BLOCK as u32;
                out.push((n.first + first, (n.count - first).min(BLOCK as u32)));
            }
        }
        for (l, r) in &mut self.split {
            l.number_leaves(out);
            r.number_leaves(out);
        }
    }
}

/// A node of a [`Piece`] tree: the piece holding it and its index there.
#[derive(Clone, Copy)]
pub(super) struct At<'a> {
    pub(super) piece: &'a Piece,
    pub(super) node: usize,
}

impl<'a> At<'a> {
    pub(super) fn get(&self) -> &'a Node2 {
        &self.piece.nodes[self.node]
    }

    /// The children of an inner node.
    pub(super) fn children(&self) -> [At<'a>; 2] {
        let n = self.get();
        if n.first == UNLINKED {
            let (l, r) = &self.piece.split[n.right as usize];
            [At { piece: l, node: 0 }, At { piece: r, node: 0 }]
        } else {
            [At { piece: self.piece, node: n.first as usize }, At { piece: self.piece, node: n.right as usize }]
        }
    }
}
