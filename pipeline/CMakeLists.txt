asmplan_stage(pipeline)
