"""The interactive viewer: the frame loop (viewer), input to scene edits (controls) and the imgui panel."""
