//! Rigid-flexible multibody dynamics: Timoshenko FE bodies, flexible joints, index-3 DAE integration
