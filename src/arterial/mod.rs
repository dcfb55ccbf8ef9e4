//! The arterial-tree generator. SKELETON: the arterial helper replaces this.
