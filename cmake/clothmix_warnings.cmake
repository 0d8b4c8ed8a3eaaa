# -Wno-missing-field-initializers: options structs are aggregate-initialised with designated
# initialisers ({.nx = 16}) and the omitted fields take their documented defaults.
# Warnings, sanitizers and reproducible floating point, applied per target (never globally).
function(clothmix_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wconversion-null -Wno-missing-field-initializers
                                           -ffp-contract=off)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 at -O3 reports false -Wrestrict on std::string concatenation (GCC bug 105329).
    target_compile_options(${target} PRIVATE -Wno-restrict)
    if(CLOTHMIX_SANITIZE)
      # With sanitizers GCC 12 reports false -Wmaybe-uninitialized inside std::regex and
      # std::function (libstdc++ headers, used by cpp-httplib).
      target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
    endif()
  endif()
  if(CLOTHMIX_WERROR AND CLOTHMIX_TOP_LEVEL)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(CLOTHMIX_ASSERT)
    target_compile_definitions(${target} PUBLIC CLOTHMIX_ENABLE_ASSERT=1)
  endif()
  if(CLOTHMIX_SANITIZE)
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
                                            -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()
