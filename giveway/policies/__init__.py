"""Everything that acts: the learned actor / critic and the scripted controllers."""
