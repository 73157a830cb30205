//! Study C: the wheeled-suspension mobile rigid–flexible manipulator (`sinew manipulator`).
