// Placeholder (issue 6: the corrected seed formula A.19); filled in by its owner.
