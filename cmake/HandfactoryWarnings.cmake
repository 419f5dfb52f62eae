# hf_target_defaults(target): warnings and sanitizers for handfactory's own code only.
function(hf_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers)
  if(HF_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

if(HF_SANITIZE)
  # Executables must link the sanitizer runtime too, whatever target they come from.
  add_link_options(-fsanitize=address,undefined)
endif()
