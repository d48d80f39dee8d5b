// Placeholder (issue 5: online identifiability tests); filled in by its owner.
