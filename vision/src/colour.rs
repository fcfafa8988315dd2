//! Colour methods (vision.md §1): shared colour maths, CCE, AMT and the HPB colour model.
