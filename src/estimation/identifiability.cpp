// Placeholder (issue 5: online identifiability); filled in by its owner.
