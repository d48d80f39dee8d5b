#pragma once
// Placeholder (issue 5: online identifiability and a stop criterion in words); filled in by its owner.
