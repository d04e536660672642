# The VLM the compiler talks to (paper section 3.2, C.2), ROS 2 params format.
# Any OpenAI-compatible chat-completions endpoint works: OpenAI, vLLM, Ollama
# (http://127.0.0.1:11434/v1), llama.cpp server, LM Studio, Qwen/Claude/Gemini gateways.
# The API key is never written here: name the environment variable that holds it.
compiler:
  ros__parameters:
    vlm:
      base_url: "https://api.openai.com/v1"
      model: "gpt-4o"
      api_key_env: "OPENAI_API_KEY"   # empty: send no Authorization header (local servers)
      connect_timeout_s: 10.0
      request_timeout_s: 120.0
      max_retries: 4                  # on 429, 5xx, timeouts, transport errors, unreadable bodies
      planning_budget_s: 240.0        # one planning step's VLM time, all attempts and waits; bibo run cuts it to fit --time-limit
      backoff_initial_s: 1.0          # doubled per retry
      backoff_max_s: 30.0             # cap on one wait, Retry-After included
      concurrency: 10                 # requests in flight at once (5 voting instances ask 2 each)
      temperature: 0.7
      max_tokens: 512                 # an answer reporting more completion tokens is refused
      max_answer_bytes: 262144        # longest HTTP body read; longer answers are refused (retried)
      prompts_dir: ""                 # empty: the prompts/ shipped in the binary
