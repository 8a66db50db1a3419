"""Reading and writing files safely: capped reads of regular files, strict JSON, declared schemas,
outputs that appear only when complete and never replace an input, text safe to show.
"""
