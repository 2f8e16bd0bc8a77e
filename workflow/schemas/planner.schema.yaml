$schema: "https://json-schema.org/draft/2020-12/schema"
description: The CoralPlan planner stage (base model, LoRA per setting and seed, controls, Table I).
type: object
additionalProperties: false
properties:
  base:
    description: >-
      'tiny' builds a small random-init Qwen2.5-VL with planner_base; otherwise a local folder
      holding Qwen2.5-VL-7B-Instruct (save_pretrained layout; nothing is ever downloaded)
    type: string
    default: tiny
  tiny:
    description: sizes and seed of the tiny base (ignored when base is a folder)
    type: object
    additionalProperties: false
    default: {}
    properties:
      seed: {type: integer, default: 0, description: torch seed of the random initialisation}
      vocab_size: {type: integer, minimum: 300, default: 1024, description: BPE vocabulary size incl. byte alphabet and special tokens}
      hidden_size: {type: integer, minimum: 16, default: 128, description: language-model hidden size}
      num_layers: {type: integer, minimum: 1, default: 2, description: language-model decoder layers}
      num_heads: {type: integer, minimum: 1, default: 4, description: attention heads (hidden_size/num_heads must be divisible by 8 for mrope)}
      num_kv_heads: {type: integer, minimum: 1, default: 2, description: key/value heads (divides num_heads)}
      intermediate_size: {type: integer, minimum: 16, default: 256, description: language-model MLP width}
      vision_hidden_size: {type: integer, minimum: 16, default: 64, description: vision tower width}
      vision_depth: {type: integer, minimum: 1, default: 2, description: vision tower blocks (the last one uses full attention)}
      vision_heads: {type: integer, minimum: 1, default: 4, description: vision attention heads}
      vision_intermediate_size: {type: integer, minimum: 16, default: 128, description: vision MLP width}
      image_size: {type: integer, minimum: 28, default: 112, description: images are resized to image_size^2 pixels (112 -> 16 image tokens)}
      initializer_range: {type: number, exclusiveMinimum: 0, default: 0.1, description: init std; 0.02 (the Qwen default) does not learn under LoRA alone}
  pretrain:
    description: >-
      pretraining of the tiny base (rules planner_pretrain_data and planner_pretrain; ignored
      when base is a folder): rendered, captioned scenes and inspection text of its own
      (resources/pretrain/lexicon.yaml), never CoralVLM records; the whole model is trained
    type: object
    additionalProperties: false
    default: {}
    properties:
      seed: {type: integer, default: 4242, description: seed of the pretraining scenes, colony meshes, captions, text and example order (must differ from data.generator.seed)}
      images: {type: integer, minimum: 1, default: 800, description: rendered and captioned scenes}
      texts: {type: integer, minimum: 1, default: 2400, description: text documents (definitions, requests, plan-slot sentences)}
      pool_share: {type: number, minimum: 0, maximum: 1, default: 0.2, description: share of scenes set in the pool with a pool target (the rest on the seabed)}
      epochs: {type: integer, minimum: 0, default: 5, description: passes over captions and text (0 keeps the random init)}
      lr: {type: number, exclusiveMinimum: 0, default: 0.002, description: AdamW learning rate (5% warm-up, linear decay to 0)}
      vision_epochs: {type: integer, minimum: 0, default: 15, description: passes of the vision stage over the augmented renders (scene-attribute heads on the pooled vision output and tissue-share heads on every token; 0 skips it)}
      vision_lr: {type: number, exclusiveMinimum: 0, default: 0.002, description: AdamW learning rate of the vision stage (5% warm-up, linear decay to 0)}
      attribute_weights:
        description: >-
          weight of each loss term of the vision stage (and of the caption batches, which
          keep it) in their weighted mean; a term not named weighs 1
        type: object
        additionalProperties: false
        default: {health: 6}
        properties:
          health: {type: number, minimum: 0}
          growth_form: {type: number, minimum: 0}
          scene_kind: {type: number, minimum: 0}
          background: {type: number, minimum: 0}
          viewpoint: {type: number, minimum: 0}
          range: {type: number, minimum: 0}
          lesion: {type: number, minimum: 0}
          tissue: {type: number, minimum: 0}
      batch_size: {type: integer, minimum: 1, default: 16, description: examples per step (a step is all captions or all text; vision stage too)}
      log_every: {type: integer, minimum: 1, default: 50, description: steps between loss lines in the log}
      threads: {type: integer, minimum: 1, default: 2, description: torch threads of the pretraining job; the base's bytes are reproducible only for the same value}
  threads:
    description: >-
      torch threads of each planner job (base, training, prediction); adapters are
      byte-identical only for the same value. 1 by default: the tiny base's small matrix
      products gain little from a second thread, so two 1-thread jobs side by side
      train about 1.6x faster than one 2-thread job on 2 cores
    type: integer
    minimum: 1
    default: 1
  seeds:
    description: training seeds; each adds one adapter per setting and its predictions
    type: array
    items: {type: integer}
    minItems: 1
    default: [42, 43, 44]
  settings:
    description: adapted settings (full = image + instruction, instruction_only, image_only)
    type: array
    items: {enum: [full, instruction_only, image_only]}
    minItems: 1
    uniqueItems: true
    default: [full, instruction_only, image_only]
  lora:
    description: LoRA on the language-model projections (vision frozen)
    type: object
    additionalProperties: false
    default: {}
    properties:
      r: {type: integer, minimum: 1, default: 16, description: LoRA rank}
      alpha: {type: number, exclusiveMinimum: 0, default: 32, description: LoRA alpha}
      dropout: {type: number, minimum: 0, maximum: 1, default: 0.0, description: LoRA dropout}
  train:
    description: optimiser and schedule (AdamW, linear decay to 0)
    type: object
    additionalProperties: false
    default: {}
    properties:
      lr: {type: number, exclusiveMinimum: 0, default: 0.003, description: learning rate (tiny base 3e-3; the 7B paper profile 1e-4)}
      epochs: {type: integer, minimum: 1, default: 5, description: passes over train + physical records}
      batch_size: {type: integer, minimum: 1, default: 8, description: records per step}
      max_steps: {type: [integer, "null"], minimum: 1, default: null, description: cap on optimiser steps (CI); null = epochs decide}
      log_every: {type: integer, minimum: 1, default: 20, description: steps between progress lines in the log}
  compute:
    description: where and in which precision the model runs (training and inference)
    type: object
    additionalProperties: false
    default: {}
    properties:
      device: {enum: [auto, cpu, cuda], default: auto, description: auto = cuda when available, else cpu}
      dtype: {enum: [float32, bfloat16], default: float32, description: weights and activations (bfloat16 for the 7B on a GPU)}
  constrained:
    description: constrained-JSON decoding (only well-formed plans can be generated); false exercises the parser fallbacks
    type: boolean
    default: true
  inference:
    type: object
    additionalProperties: false
    default: {}
    description: batched greedy generation
    properties:
      batch_size: {type: integer, minimum: 1, default: 32, description: records per generate call (left-padded)}
      max_new_tokens: {type: integer, minimum: 1, default: 64, description: generation budget per record}
  eval_splits:
    description: splits every model is scored on (synthetic test and wild)
    type: array
    items: {enum: [test, wild, val]}
    minItems: 1
    default: [test, wild]
  shuffle_seeds:
    description: one image reassignment (derangement within the split) per seed, for every full model
    type: array
    items: {type: integer}
    default: [0, 1, 2]
  counterfactual:
    type: object
    additionalProperties: false
    default: {}
    description: counterfactual probes (beyond the paper)
    properties:
      split: {type: string, default: test, description: split the probes draw from}
      seed: {type: integer, default: 7, description: seed of the partner draw}
  resources:
    type: object
    additionalProperties: false
    default: {}
    description: Snakemake resources of the planner jobs
    properties:
      train_mem_mb: {type: integer, default: 3000, description: mem_mb of a training job}
      train_runtime: {type: integer, default: 60, description: runtime (minutes) of a training job}
      predict_mem_mb: {type: integer, default: 3000, description: mem_mb of a prediction job}
      predict_runtime: {type: integer, default: 60, description: runtime (minutes) of a prediction job}
