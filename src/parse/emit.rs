//! AST → netlist text (`Display`). SKELETON: the arterial helper replaces this.
