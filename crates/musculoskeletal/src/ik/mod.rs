//! Marker inverse kinematics (OpenSim InverseKinematicsTool): weighted least squares over
//! markers and coordinate tasks, frame by frame.
