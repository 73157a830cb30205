//! `sinew so`: OpenSim static optimisation from flags or an AnalyzeTool setup file.
