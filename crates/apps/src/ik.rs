//! `sinew ik`: marker inverse kinematics from flags or an OpenSim IK setup file.
