"""Raw robot and hand logs: writers (``write.py``: ROS 2 MCAP; ``encodings.py``: the other
accepted encodings), readers (``readers/``) and deterministic synthetic logs (``synthetic.py``). The contract they follow is
``schemas/LOG_CONTRACT.md`` (machine-readable: ``schemas/contract.py``).

Nothing heavy is imported here: ``hand`` start-up must stay fast.
"""
