//! Finite elements for magnetostatics: elements, quadrature, assembly, materials (B–H),
//! boundary conditions and solvers.
