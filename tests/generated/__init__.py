"""Generated designs (issue 22): hypothesis strategies of valid specs, their property, and mutations into invalid ones."""
