#include "harmodt/model/config.h"

namespace harmodt::model {

void ModelConfig::ApplyPreset(const std::string& name) {
  if (name == "paper") {
    layers = 6, heads = 8, embed = 256;
  } else if (name == "small") {
    layers = 3, heads = 1, embed = 128;
  } else if (name == "tiny") {  // for tests and the synthetic demo
    layers = 2, heads = 2, embed = 32;
  } else {
    core::FailUsage("model.preset '{}': expected paper, small or tiny", name);
  }
  preset = name;
}

void ModelConfig::Validate() const {
  HARMODT_REQUIRE(layers >= 1, "model.layers must be >= 1 (got {})", layers);
  HARMODT_REQUIRE(heads >= 1 && embed % heads == 0, "model.heads must divide model.embed ({} % {} != 0)",
                  embed, heads);
  HARMODT_REQUIRE(embed >= 1, "model.embed must be >= 1");
  HARMODT_REQUIRE(context >= 1, "model.context must be >= 1 (got {})", context);
  HARMODT_REQUIRE(prompt_length >= 0, "model.prompt_length must be >= 0 (got {})", prompt_length);
  HARMODT_REQUIRE(dropout >= 0 && dropout < 1, "model.dropout must be in [0, 1) (got {})", dropout);
  HARMODT_REQUIRE(activation == "relu" || activation == "gelu",
                  "model.activation '{}': expected relu or gelu", activation);
  HARMODT_REQUIRE(max_ep_len >= 1, "model.max_ep_len must be >= 1");
  HARMODT_REQUIRE(task_embed_dim >= 0, "model.task_embed_dim must be >= 0");
}

}  // namespace harmodt::model
